"""Run a scenario on the pymunk simulator: the library behind ``mapfocus run``.

:func:`run_scenario` builds the :class:`~mapfocus.sim.world.SimWorld` of a
:class:`~mapfocus.lang.scenario.Scenario`, compiles each robot's rule set into its
own pipeline (:class:`~mapfocus.robot.team.Team`: sensors -> World Modeler -> Map
Focuser -> Selector -> behaviour tree -> adapter), and steps everything in
lockstep until the mission is complete or the time limit ends it. It returns
a :class:`RunResult` whose :meth:`~RunResult.summary` is what
``mapfocus run --json`` prints.

The trace
    One JSON object per line (``trace.jsonl`` when an output folder is
    given): a ``header`` (scenario, seed, arena, home as ``[x0, y0, x1, y1]``,
    item count and radius, robots with radius, range-scanner range and
    camera range and field of view in degrees, focus), then
    per step a ``step`` record -- ground-truth poses, held items, each
    robot's active behaviour (``NAME`` or ``NAME@role`` for a CB) and
    world-model and focused-map sizes; headings in radians counter-clockwise
    from +x), the
    events of the step (messages sent, delivered and lost, grips, releases,
    deliveries, refused task-rule violations, faults starting and ending:
    ``fault start NAME KIND ROBOTS``, ``fault end NAME``) and, in a scenario
    with faults, the robots ``stopped`` then (the header then lists the
    ``faults``) -- and, whenever a robot's
    decision changes (FSA state, behaviour, role, rule, transition, or any
    condition's value), a ``decision`` record with all of them: the record
    in force at any time explains that robot's choice then. A final
    ``summary`` line repeats the run's summary. ``trace_sha256`` is the
    SHA-256 of every line before the summary (exact float reprs, sorted
    keys; :mod:`mapfocus.sim.trace`): the same scenario, rules and seed give
    the same digest.

>>> from mapfocus.lang.scenario import load_scenario
>>> sc = load_scenario("scenarios/foraging.yaml").with_overrides(robots=2, items=1)
>>> result = run_scenario(sc, time_limit=5.0)
>>> s = result.summary()
>>> s["robots"], s["pucks"], s["timed_out"], s["sim_time_s"]
(2, 1, True, 5.0)
"""

from __future__ import annotations

import contextlib
import dataclasses
import gc
import json
import math
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, Protocol

from mapfocus.lang.rules import RuleSet, load_rules
from mapfocus.lang.scenario import Scenario
from mapfocus.lang.selector import Decision
from mapfocus.robot.team import Team, TeamOptions, check_engine
from mapfocus.sim.trace import TraceDigest, trace_line
from mapfocus.sim.world import SimWorld

__all__ = ["ACTING_DISTANCE", "SNAPSHOT_AT", "RunObserver", "RunResult", "focus_snapshot",
           "format_summary", "frozen_heap", "load_team_rules", "run_scenario"]

#: Seconds of simulated time at which the focus snapshot (Fig. 5) is taken by default.
SNAPSHOT_AT = 60.0
#: A robot that moves this far (m) from where it last acted is acting again
#: (``idle_at_end_s``): less than a step at full speed (0.5 m/s x 0.05 s), well
#: above what a robot pushed against another creeps in a contact.
ACTING_DISTANCE = 0.01


@dataclass
class RunResult:
    """What a run produced (everything but the trace lines, which stream)."""

    scenario: Scenario
    robots: int
    delivered: int
    first_delivery_s: float | None
    completion_s: float | None
    sim_time_s: float
    wall_s: float
    timed_out: bool
    messages: int
    behaviour_switches: int
    violations: int
    trace_sha256: str
    steps: int
    time_limit_s: float = 0.0
    decision_work: int = 0  # work units of every decision computed, all robots
    #: Under bounded computation only (None with free computation): the work
    #: every robot's mind did (background, and decisions started), items by
    #: kind (totals over robots),
    #: priced in units, and the decisions' latency from decide to commit (of
    #: those committed; a robot whose background work outgrows its processor
    #: commits none, which the age of the oldest decision still in the making
    #: at the end shows).
    compute_work: dict[str, int] | None = None
    compute_units: float | None = None
    decision_latency_mean_s: float | None = None
    decision_latency_max_s: float | None = None
    decisions_committed: int | None = None
    decision_pending_max_s: float | None = None
    #: Simulated seconds at the end in which no robot that was not stopped
    #: moved :data:`ACTING_DISTANCE` or sent a message: a run that times out
    #: with this near 0 had robots still acting; a large one is a stall.
    idle_at_end_s: float = 0.0
    #: For each robot a fault stopped while another robot had it as partner:
    #: ``{"stopped", "partner", "at_s", "after_s"}``, ``after_s`` the simulated
    #: seconds until the partner gave it up (its cooperative behaviour's
    #: timeout, issue 13's recovery), None if it still had not at the end.
    partner_release: list[dict[str, Any]] = field(default_factory=list)
    files: list[str] = field(default_factory=list)
    #: Only in runs that enable them (a run without has the summary it had):
    #: background messages sent (``background_traffic:``), and items that
    #: vanished and relocations made (``dynamic_items:``).
    background_messages: int | None = None
    vanished: int | None = None
    relocated: int | None = None
    #: Communication objects per robot, in the world models and in the focused
    #: maps, averaged over samples taken once per simulated second (what the
    #: message load and the communication metric's cut are measured by).
    communications_wm_mean: float = 0.0
    communications_fm_mean: float = 0.0

    def summary(self) -> dict[str, Any]:
        """The run's summary: the fields of ``mapfocus run --json``."""
        sc = self.scenario
        return {
            "scenario": sc.name, "seed": sc.seed, "robots": self.robots,
            "focus": "on" if sc.focus.enabled else "off", "strength": sc.focus.strength,
            "pucks": sc.items.count if sc.items.positions is None else len(sc.items.positions),
            "delivered": self.delivered, "first_delivery_s": self.first_delivery_s,
            "completion_s": self.completion_s, "sim_time_s": self.sim_time_s,
            "wall_s": self.wall_s, "timed_out": self.timed_out, "messages": self.messages,
            "behaviour_switches": self.behaviour_switches, "violations": self.violations,
            "trace_sha256": self.trace_sha256, "steps": self.steps,
            "time_limit_s": self.time_limit_s, "compute_rate": sc.compute.rate,
            "ablation": sc.ablation.label, "focus_exempt": list(sc.ablation.focus_exempt),
            "decision_work": self.decision_work, "idle_at_end_s": self.idle_at_end_s,
            **self._compute_fields(),
            "partner_release": [dict(r) for r in self.partner_release],
            "communications_wm_mean": self.communications_wm_mean,
            "communications_fm_mean": self.communications_fm_mean,
            **self._load_fields(),
        }

    def _compute_fields(self) -> dict[str, Any]:
        """The summary fields of bounded computation, if a rate is set:
        ``work_<kind>`` (items, all robots), ``work_units`` (priced) and the
        decision latency (s); a free run's summary has none of them."""
        if self.compute_work is None:
            return {}
        return {**{f"work_{k}": v for k, v in self.compute_work.items()},
                "work_units": self.compute_units,
                "decision_latency_mean_s": self.decision_latency_mean_s,
                "decision_latency_max_s": self.decision_latency_max_s,
                "decisions_committed": self.decisions_committed,
                "decision_pending_max_s": self.decision_pending_max_s}

    def _load_fields(self) -> dict[str, Any]:
        """The summary fields of background traffic and dynamic items, if enabled."""
        sc = self.scenario
        out: dict[str, Any] = {}
        if sc.background.enabled:
            out.update(background_rate=sc.background.rate,
                       background_messages=self.background_messages)
        if sc.dynamic_items.enabled:
            out.update(relocate_rate=sc.dynamic_items.relocate_rate,
                       vanish_rate=sc.dynamic_items.vanish_rate, vanished=self.vanished,
                       relocated=self.relocated)
        return out


def format_summary(result: RunResult) -> str:
    """The run's summary as readable text."""
    s = result.summary()

    def secs(v: float | None) -> str:
        return "-" if v is None else f"{v:.1f} s"

    end = "time limit reached" if s["timed_out"] else "mission complete"
    lines = [
        f"{s['scenario']}: {s['robots']} robots, seed {s['seed']}, focus {s['focus']}"
        + ("" if s["strength"] is None else f" (strength {s['strength']})"),
        f"  delivered           {s['delivered']} / {s['pucks']} ({end})",
        f"  first item home     {secs(s['first_delivery_s'])}",
        f"  mission completed   {secs(s['completion_s'])}",
        f"  simulated           {s['sim_time_s']:.1f} s in {s['wall_s']:.1f} s wall",
        f"  messages sent       {s['messages']}",
        f"  behaviour switches  {s['behaviour_switches']}",
        f"  refused violations  {s['violations']}",
        *([f"  background sent     {s['background_messages']} "
           f"({s['background_rate']:g} messages/s)"] if "background_messages" in s else []),
        *([f"  items relocated     {s['relocated']}, vanished {s['vanished']}"]
          if "vanished" in s else []),
        *([f"  computation         {s['work_units']:g} units at {s['compute_rate']:g}/s, "
           f"{s['decisions_committed']} decisions, latency {secs(s['decision_latency_mean_s'])}"
           f" mean, {secs(s['decision_latency_max_s'])} max"] if "work_units" in s else []),
        f"  trace sha256        {s['trace_sha256']}",
    ]
    lines += [f"  wrote               {f}" for f in result.files]
    return "\n".join(lines)


class _Trace:
    """Streams trace lines to a digest and, optionally, a file."""

    def __init__(self, sink: IO[str] | None,
                 taps: Sequence[Callable[[str], None]] = ()) -> None:
        self.digest = TraceDigest()
        self.sink = sink
        self.taps = tuple(taps)

    def write(self, record: dict[str, Any]) -> None:
        line = trace_line(record)
        self.digest.add(line)
        if self.sink is not None:
            self.sink.write(line + "\n")
        for tap in self.taps:  # a live page (run --live): the very lines of the file
            tap(line)


class RunObserver(Protocol):
    """Watches a run without changing it (:mod:`mapfocus.sim.monitor`: the
    Groot2 servers of ``--monitor``, ``--btlog``, ``--pace``).

    ``start`` is called once the team is built, ``step(t)`` after every
    step (``t``: the simulated time the step's trees ticked at), ``close``
    when the run ends, however it ends. An observer reads the team only.
    An observer that also has a ``trace_line(line)`` method is handed
    every trace line (but the summary) as it is written, whether or not a
    file is (:mod:`mapfocus.viz.replay.live`: ``run --live``).
    """

    def start(self, team: Team[SimWorld], rules: dict[str, RuleSet]) -> None: ...

    def step(self, t: float) -> None: ...

    def close(self) -> None: ...


def load_team_rules(scenario: Scenario) -> dict[str, RuleSet]:
    """Each robot's rule set (every distinct file loaded once), by robot id,
    its rule parameters bound to the scenario's ``params:`` (each file gets
    the values of the parameters it declares)."""
    cache: dict[str, RuleSet] = {}
    out: dict[str, RuleSet] = {}
    given = dict(scenario.params)
    for entry in scenario.robots():
        path = scenario.rules_for(entry.type)
        if path not in cache:
            rules = load_rules(path)
            mine = {k: v for k, v in given.items() if k in rules.params}
            cache[path] = load_rules(path, params=mine) if mine else rules
        out[entry.id] = cache[path]
    return out


def run_scenario(scenario: Scenario, *, out_dir: str | Path | None = None,
                 time_limit: float | None = None, snapshot_robot: str | None = None,
                 snapshot_at: float = SNAPSHOT_AT,
                 progress: Callable[[float, int], None] | None = None,
                 engine: str = "fast", observers: Sequence[RunObserver] = ()) -> RunResult:
    """Run ``scenario`` to completion or its time limit (``time_limit``
    overrides the scenario's); write ``trace.jsonl`` and ``focus.json`` (one
    robot's world model and focused map at ``snapshot_at`` s, or at the end
    if sooner) to ``out_dir`` if given. ``progress(sim_time, delivered)``
    is called about once per simulated second. ``engine`` is ``fast`` or
    ``reference`` (:data:`~mapfocus.robot.team.ENGINES`): the same trace, the
    reference slower (it is what the fast one is tested against).
    ``observers`` watch the run (:class:`RunObserver`): the same trace with
    or without them."""
    limit = scenario.time_limit if time_limit is None else time_limit
    world = SimWorld(scenario, engine=check_engine(engine))
    rules = load_team_rules(scenario)
    team = Team.build(rules, world, seed=scenario.seed,
                      options=TeamOptions.for_scenario(scenario, engine=engine))
    watched = snapshot_robot or min(team.members)
    if watched not in team.members:
        raise ValueError(f"no robot {watched!r} in the team (robots: {sorted(team.members)})")
    out = Path(out_dir) if out_dir is not None else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    with frozen_heap(), _open(out, "trace.jsonl") as sink, _watching(observers, team, rules):
        wall0 = time.perf_counter()
        trace = _Trace(sink, [tap for o in observers
                              if (tap := getattr(o, "trace_line", None)) is not None])
        trace.write(_header(scenario, world, limit))
        loop = _Loop(team, world, trace)
        snap: dict[str, Any] | None = None
        every = max(1, round(1.0 / scenario.dt))
        while not world.complete and world.now < limit - scenario.dt * 1e-6:
            t = world.now
            loop.step()
            for observer in observers:
                observer.step(t)
            if snap is None and world.now >= snapshot_at - 1e-9:
                snap = focus_snapshot(team, watched)
            if progress is not None and world.tick % every == 0:
                progress(world.now, len(world.delivered))
        if snap is None:
            snap = focus_snapshot(team, watched)
        result = _result(scenario, world, loop, trace.digest.hexdigest(),
                         time.perf_counter() - wall0, limit)
        if sink is not None:
            sink.write(trace_line({"type": "summary", **result.summary()}) + "\n")
    if out is not None:
        (out / "focus.json").write_text(json.dumps(snap, indent=1, sort_keys=True) + "\n")
        result.files = [str(out / "trace.jsonl"), str(out / "focus.json")]
    return result


@contextlib.contextmanager
def _watching(observers: Sequence[RunObserver], team: Team[SimWorld],
              rules: dict[str, RuleSet]) -> Iterator[None]:
    """Start the observers; close every one started, however the run ends."""
    with contextlib.ExitStack() as stack:
        for observer in observers:
            observer.start(team, rules)
            stack.callback(observer.close)
        yield


@contextlib.contextmanager
def frozen_heap() -> Iterator[None]:
    """Keep the cyclic garbage collector off what exists now (the world, the
    team, its compiled trees) until the block ends.

    A team of a thousand robots holds millions of objects that live as long
    as the run; every full collection walked them all (about 100 ms each, a
    large share of a 1000-robot run). Frozen (:func:`gc.freeze`), they are
    left out of collections; garbage made during the run is still collected,
    and the heap is unfrozen at the end, so a process that runs many
    scenarios (a sweep worker) does not keep their garbage. Collection
    changes no result: it only frees memory.
    """
    gc.collect()
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()


class _Loop:
    """One step of the team and its trace records."""

    def __init__(self, team: Team[SimWorld], world: SimWorld, trace: _Trace) -> None:
        self.team, self.world, self.trace = team, world, trace
        self.last: dict[str, tuple[Any, ...]] = {}
        self.active: dict[str, str] = {}
        self.switches = 0
        self.work = 0
        #: The last time a robot not stopped moved ACTING_DISTANCE from where
        #: it was then (``anchors``) or a message went on the air.
        self.last_acting = world.now
        self.anchors: dict[str, tuple[float, float]] = {}
        self.sent = 0
        #: Robots stopped so far, and (stopped, partner) -> the release record
        #: of partners that have not given the stopped robot up yet.
        self.halted: frozenset[str] = frozenset()
        self.waiting: dict[tuple[str, str], dict[str, Any]] = {}
        self.released: list[dict[str, Any]] = []
        #: Communication objects counted (world models, focused maps) and the
        #: robot-samples they were counted over (:meth:`_count_messages`).
        self.comm_wm = self.comm_fm = 0
        self.comm_samples = 0
        self._sample_every = max(1, round(1.0 / world.dt))

    def step(self) -> None:
        t = self.world.now
        decided = self.team.step()
        for rid, d in decided:
            self._decision(t, rid, d)
        record = self.world.snapshot()
        for row in record["robots"]:
            m = self.team.members[row[0]]
            row += [self.active.get(row[0], ""), len(m.modeler.view), len(m.ctx.focused_map)]
        faults = self.world.faults
        halted = faults.halted if faults is not None else frozenset()
        if halted:  # only then: other steps are as they were
            record["stopped"] = sorted(halted)
        self._watch(record["robots"], halted)
        if self.waiting or halted != self.halted:
            self._partners(halted)
        self.trace.write({"type": "step", **record, "events": self.world.take_events()})
        if self.world.tick % self._sample_every == 0:
            self._count_messages()

    def _count_messages(self) -> None:
        """Count every robot's communication objects, in its world model and in
        its focused map (reads only: the run is the same with or without)."""
        for m in self.team.members.values():
            snapshot = m.modeler.view.snapshot()
            self.comm_wm += sum(1 for o in snapshot.serial() if o.type == "communication")
            self.comm_fm += len(m.ctx.focused_map.of_type("communication"))
            self.comm_samples += 1

    def _watch(self, rows: list[list[Any]], halted: frozenset[str]) -> None:
        """Note the time if a robot acted this step (for ``idle_at_end_s``)."""
        sent, anchors = self.world.radio.sent, self.anchors
        acting = sent != self.sent
        if not acting:
            for row in rows:
                rid = row[0]
                if rid in halted:
                    continue
                a = anchors.get(rid)
                if a is None or math.hypot(row[1] - a[0], row[2] - a[1]) >= ACTING_DISTANCE:
                    acting = True
                    break
        if acting:
            self.sent, self.last_acting = sent, self.world.now
            self.anchors = {row[0]: (row[1], row[2]) for row in rows}

    def _partners(self, halted: frozenset[str]) -> None:
        """Note who had a newly stopped robot as partner, and when each gave it up."""
        members, now = self.team.members, self.world.now
        for rid in sorted(halted - self.halted):
            for mid, m in members.items():
                if mid not in halted and m.ctx.partner == rid:
                    record: dict[str, Any] = {"stopped": rid, "partner": mid,
                                              "at_s": round(now, 9), "after_s": None}
                    self.waiting[(rid, mid)] = record
                    self.released.append(record)
        self.halted = halted
        for (rid, mid), record in list(self.waiting.items()):
            if members[mid].ctx.partner != rid:
                record["after_s"] = round(now - record["at_s"], 9)
                del self.waiting[(rid, mid)]

    def _decision(self, t: float, rid: str, d: Decision) -> None:
        self.work += d.work
        key = d.key
        if rid in self.active and self.active[rid] != key:
            self.switches += 1
        self.active[rid] = key
        conditions = dict(sorted(d.conditions.items()))
        sig = (d.state, key, d.rule, d.fired, tuple(conditions.items()), d.choice)
        if self.last.get(rid) == sig:
            return
        self.last[rid] = sig
        self.trace.write({"type": "decision", "t": t, "robot": rid, "state": d.state,
                          "behaviour": d.behaviour, "role": d.role, "rule": d.rule,
                          "fired": d.fired, "conditions": conditions, "choice": d.choice,
                          "work": d.work})


def focus_snapshot(team: Team[SimWorld], robot: str) -> dict[str, Any]:
    """One robot's world model and focused map now, as plain data (Fig. 5)."""
    m = team.members[robot]
    state = m.ctx.adapter.state()
    return {"robot": robot, "t": team.world.now, "tick": team.world.tick,
            "pose": [state.pose.x, state.pose.y, state.heading],
            "world_model": [_obj(o) for o in sorted(m.modeler.view.snapshot().values(),
                                                     key=lambda o: o.id)],
            "focused_map": [_obj(o) for o in sorted(m.ctx.focused_map, key=lambda o: o.id)]}


def _obj(o: Any) -> dict[str, Any]:
    loc = o.location
    x, y = (loc.x, loc.y) if hasattr(loc, "x") else (None, None)
    return {"id": o.id, "type": o.type, "x": x, "y": y,
            "attributes": {k: _plain(v) for k, v in sorted(o.attributes.items())}}


def _plain(v: Any) -> Any:
    if isinstance(v, str | int | float | bool) or v is None:
        return v if not (isinstance(v, float) and not math.isfinite(v)) else str(v)
    if isinstance(v, tuple | list):
        return [_plain(x) for x in v]
    return str(v)


def _header(sc: Scenario, world: SimWorld, limit: float | None = None) -> dict[str, Any]:
    """The trace's first record. ``time_limit`` is ``limit``, the limit the run
    uses (``run_scenario``'s ``time_limit`` if given, else the scenario's, as
    for ``limit=None``):
    ``mapfocus run --time-limit 60`` and a sweep's run with ``time_limit=60``
    (which overrides the scenario) write the same header, so a stored run's
    trace SHA-256 can be checked again with ``mapfocus run``."""
    types = {e.id: e.type for e in sc.robots()}  # once: a thousand robots are read here
    robots = [{"id": r.robot_id, "type": types[r.robot_id],
               "radius": r.kind.radius, "range": r.kind.range.range,
               # no camera (camera: none): nothing to draw
               "camera_range": r.kind.camera.range if r.kind.camera else 0.0,
               "camera_fov": r.kind.camera.fov_degrees if r.kind.camera else 0.0}
              for r in world.robots]
    return {"type": "header", "scenario": sc.name, "seed": sc.seed, "dt": sc.dt,
            "arena": {"width": sc.arena.width, "height": sc.arena.height,
                      "home": list(world.home_box)},
            "item_radius": sc.items.radius, "items": len(world.item_states()),
            "support_radius": sc.task.support_radius,
            "robots": robots, "focus": dataclasses.asdict(sc.focus),
            "time_limit": float(sc.time_limit if limit is None else limit),
            # only with faults: a fault-free trace's header is as it was
            **({"faults": [{"name": f.name, "kind": f.kind} for f in sc.faults]}
               if sc.faults else {}),
            # likewise only when enabled: a run without has the header it had
            **({"background_traffic": dataclasses.asdict(sc.background)}
               if sc.background.enabled else {}),
            **({"dynamic_items": dataclasses.asdict(sc.dynamic_items)}
               if sc.dynamic_items.enabled else {})}


def _result(sc: Scenario, world: SimWorld, loop: _Loop, sha: str, wall: float,
            limit: float) -> RunResult:
    first = world.delivered[0].time if world.delivered else None
    done = world.complete
    return RunResult(
        scenario=sc, robots=len(world.robots), delivered=len(world.delivered),
        first_delivery_s=first, completion_s=world.now if done else None,
        sim_time_s=round(world.now, 9), wall_s=round(wall, 3), timed_out=not done,
        messages=world.radio.sent, behaviour_switches=loop.switches,
        violations=world.violations, trace_sha256=sha, steps=world.tick, time_limit_s=limit,
        decision_work=loop.work, idle_at_end_s=round(world.now - loop.last_acting, 9),
        **_compute_result(loop.team),
        partner_release=loop.released,
        background_messages=None if world.background is None else world.background.sent,
        vanished=len(world.vanished), relocated=world.relocated,
        communications_wm_mean=round(loop.comm_wm / max(1, loop.comm_samples), 6),
        communications_fm_mean=round(loop.comm_fm / max(1, loop.comm_samples), 6))


def _compute_result(team: Team[SimWorld]) -> dict[str, Any]:
    """:class:`RunResult`'s bounded-computation fields (none when computation is free)."""
    if team.compute_rate is None:
        return {}
    work = team.work()
    latencies = team.latencies()
    now = team.world.now
    waiting = [now - team.processor(rid).started for rid in sorted(team.pending)]
    return {"compute_work": work.as_dict(),
            "compute_units": round(team.compute_costs.price(work), 6),
            "decision_latency_mean_s": round(sum(latencies) / len(latencies), 6)
            if latencies else None,
            "decision_latency_max_s": round(max(latencies), 6) if latencies else None,
            "decisions_committed": len(latencies),
            "decision_pending_max_s": round(max(waiting, default=0.0), 6)}


def _open(out: Path | None, name: str) -> Any:
    """The trace file in ``out``, or no file at all (the digest is still made)."""
    return contextlib.nullcontext() if out is None else open(out / name, "w", encoding="utf-8")
