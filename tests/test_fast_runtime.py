"""The fast runtime against the reference, and the exact model fast paths (issue 12).

:class:`~mapfocus.runtime.fast.FastRuntime` must play out exactly what
:class:`~mapfocus.runtime.simulated.SimulatedRuntime` plays out. The proof is
differential: the two runtimes, each with its own World Modeler and fresh
copies of the same scripted sensors and entities (periods, latencies,
phases, busy drops, None readings, bad batches, faults, entities and sensors
reading the model, sensors added late), are run to the same random sequence
of ``run_until`` times, and must give the same trace (``record=True``), the
same world model (objects in their order, versions, change log), the same
observations by every sensor (what ``interpret`` saw) and entity, and the
same exceptions at the same calls. Then whole runs: the shipped scenario
gives the same trace SHA-256 on either runtime.

The model's fast paths (:mod:`mapfocus.model.worldmodel`,
:mod:`mapfocus.model.modeler`, :mod:`mapfocus.model.perception`) are shared by
both engines; their proof is the whole-run digests (unchanged from before
they were written: 844ca18a... and b2d50f55... for seeds 1 and 2, noted in
the change's report, not pinned here since the scenario's rates may change),
plus the tests below that compare each rewritten function with its former
code, kept here as the oracle.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mapfocus.errors import MapFocusError
from mapfocus.model.modeler import Delete, Insert, Op, SensorProcessor, Update, Upsert, WorldModeler
from mapfocus.model.objecttypes import AttributeSpec, ObjectType, TypeRegistry
from mapfocus.model.perception import Camera, CameraSpec, Frame, RangeScanners, Scan, Sighting
from mapfocus.model.space import EVERYWHERE, Point
from mapfocus.model.worldmodel import Snapshot
from mapfocus.model.worldobject import WorldObject
from mapfocus.runtime import FastRuntime, PeriodicEntity, ScheduleError, SimulatedRuntime

Runtime = SimulatedRuntime | FastRuntime
RUNTIMES: tuple[type[SimulatedRuntime] | type[FastRuntime], ...] = (SimulatedRuntime, FastRuntime)


# -- scripted sensors and entities ------------------------------------------------------
@dataclass(frozen=True)
class SensorScript:
    """How a scripted sensor behaves (drawn by hypothesis, built fresh per runtime)."""

    name: str
    period_ms: int
    latency_ms: int
    phase_ms: int
    silent_every: int  # every k-th read is None (0: never)
    bad_at: int  # the k-th interpretation inserts an id that exists (0: never)
    fail_at: int  # the k-th read raises (0: never)
    lazy: bool  # interpret returns a generator (drained at acquisition)


class ScriptFaultError(MapFocusError):
    """Raised by a scripted sensor or entity on purpose."""


@dataclass
class ScriptedSensor:
    """Writes its own object and a trail of objects; reads the model it is shown."""

    script: SensorScript
    reads: int = 0
    interpretations: int = 0
    #: (t, snapshot version, the snapshot's objects) at every interpretation.
    saw: list[tuple[float, int, tuple[WorldObject, ...]]] = field(default_factory=list)

    @property
    def name(self) -> str:
        return self.script.name

    @property
    def period(self) -> float:
        return self.script.period_ms / 1000

    @property
    def latency(self) -> float:
        return self.script.latency_ms / 1000

    @property
    def phase(self) -> float:
        return self.script.phase_ms / 1000

    def read(self, t: float) -> Any:
        self.reads += 1
        if self.script.fail_at and self.reads == self.script.fail_at:
            raise ScriptFaultError(f"{self.name}: read {self.reads} fails")
        if self.script.silent_every and self.reads % self.script.silent_every == 0:
            return None
        return (self.reads, t)

    def interpret(self, reading: Any, world: Snapshot, t: float) -> Iterable[Op]:
        self.interpretations += 1
        self.saw.append((t, world.version, world.serial()))
        ops = self._ops(reading, world, t)
        return iter(ops) if self.script.lazy else ops

    def _ops(self, reading: Any, world: Snapshot, t: float) -> list[Op]:
        k, when = reading
        me = self.name
        ops: list[Op] = [Upsert(WorldObject(me, "obstacle", Point(k, when), {"n": len(world)},
                                            timestamp=t, source=f"sensor:{me}"))]
        trail = f"{me}-{k % 4}"
        if trail in world:  # the model decides: delete an old trail object, or add one
            ops.append(Delete(trail, missing_ok=k % 3 == 0))
        else:
            ops.append(Insert(WorldObject(trail, "item", EVERYWHERE if k % 2 else Point(k, 0),
                                          timestamp=when)))
        if self.script.bad_at and self.interpretations == self.script.bad_at:
            ops.append(Insert(WorldObject(me, "obstacle")))  # already there: refused batch
        return ops


@dataclass
class Watcher:
    """A periodic entity that records what it sees of the model at every step."""

    modeler: WorldModeler
    name: str = "watcher"
    period: float = 0.05
    phase: float = 0.0
    fail_at: int = 0
    steps: int = 0
    saw: list[tuple[float, int, tuple[str, ...]]] = field(default_factory=list)

    def step(self, t: float) -> None:
        self.steps += 1
        if self.fail_at and self.steps == self.fail_at:
            raise ScriptFaultError(f"{self.name}: step {self.steps} fails")
        view = self.modeler.view
        self.saw.append((t, view.version, tuple(view.snapshot())))


@dataclass
class Rig:
    """One runtime with its own modeler, sensors and entities."""

    runtime: Runtime
    modeler: WorldModeler
    sensors: list[ScriptedSensor]
    watchers: list[Watcher]


def _types() -> TypeRegistry:
    return TypeRegistry({"obstacle": ObjectType("obstacle", {"n": AttributeSpec("n", "int")},
                                                placement="point"),
                         "item": ObjectType("item")})


def _rig(kind: type[SimulatedRuntime] | type[FastRuntime], scripts: Sequence[SensorScript],
         entities: Sequence[tuple[int, int, int]], *, record: bool, start: float) -> Rig:
    modeler = WorldModeler(types=_types())
    sensors = [ScriptedSensor(s) for s in scripts]
    watchers = [Watcher(modeler, f"w{i}", period=p / 1000, phase=ph / 1000, fail_at=f)
                for i, (p, ph, f) in enumerate(entities)]
    ents: list[PeriodicEntity] = list(watchers)
    procs: list[SensorProcessor] = list(sensors)
    runtime = kind(modeler, procs, ents, record=record, start=start)
    return Rig(runtime, modeler, sensors, watchers)


def _state(rig: Rig) -> dict[str, object]:
    """Everything observable of a rig, to compare with ``==``."""
    view = rig.modeler.view
    snap = view.snapshot()
    with view.reading() as cols:
        tables = [(t.type, t.n, t.versions().tolist(), t.alive().tolist(),
                   [None if o is None else o.id for o in t.batch().objects])
                  for t in cols.tables()]
    return {
        "now": rig.runtime.now,
        "version": view.version,
        "objects": snap.serial(),
        "changes": [(c.version, c.kind, c.obj) for c in view.changes_since(0)],
        "tables": tables,
        "sensors": [(s.reads, s.interpretations, s.saw) for s in rig.sensors],
        "watchers": [(w.steps, w.saw) for w in rig.watchers],
        "trace": list(rig.runtime.trace),
    }


def _run(rig: Rig, end: float) -> str | None:
    """``run_until(end)``; the fault it raised, if any, by type and message."""
    try:
        rig.runtime.run_until(end)
    except (MapFocusError, ScheduleError) as exc:
        return f"{type(exc).__name__}: {exc}"
    return None


sensor_scripts = st.lists(
    st.builds(SensorScript,
              name=st.sampled_from(["camera", "range", "radio", "gps"]),
              period_ms=st.sampled_from([10, 20, 50, 100, 200]),
              latency_ms=st.sampled_from([0, 0, 1, 20, 50, 200, 250]),
              phase_ms=st.sampled_from([0, 0, 5, 10, 25]),
              silent_every=st.sampled_from([0, 0, 2, 3]),
              bad_at=st.sampled_from([0, 0, 0, 3]),
              fail_at=st.sampled_from([0, 0, 0, 0, 5]),
              lazy=st.booleans()),
    min_size=0, max_size=4, unique_by=lambda s: s.name)
entity_specs = st.lists(st.tuples(st.sampled_from([50, 100, 200]),  # period (ms)
                                  st.sampled_from([0, 0, 10, 50]),  # phase (ms)
                                  st.sampled_from([0, 0, 0, 4])),  # fail at step k
                        max_size=3)
# Steps between run_until ends: as a team takes them (a step and 1e-9 s past
# it), zero-length calls, exact instants and odd ones.
steps = st.lists(st.sampled_from([0.0, 1e-9, 0.001, 0.01, 0.05, 0.05, 0.05, 0.1, 0.2, 0.3337]),
                 min_size=1, max_size=40)


# -- the differential ----------------------------------------------------------------
@settings(max_examples=150, deadline=None)
@given(scripts=sensor_scripts, entities=entity_specs, dts=steps,
       start=st.sampled_from([0.0, 0.0, 10.0]), record=st.booleans(),
       late=st.one_of(st.none(), st.tuples(st.integers(0, 39), st.sampled_from([0, 20]))))
def test_the_fast_runtime_does_what_the_reference_does(
        scripts: list[SensorScript], entities: list[tuple[int, int, int]], dts: list[float],
        start: float, record: bool, late: tuple[int, int] | None) -> None:
    """Same events, same order, same drops, same model, same observations, same faults."""
    rigs = [_rig(kind, scripts, entities, record=record, start=start) for kind in RUNTIMES]
    end = start
    for k, dt in enumerate(dts):
        end += dt
        if late is not None and late[0] == k:  # a sensor registered mid-run starts at now
            for rig in rigs:
                extra = ScriptedSensor(SensorScript("late", 30, 10, late[1], 0, 0, 0, False))
                rig.sensors.append(extra)
                rig.runtime.add_sensor(extra)
        faults = [_run(rig, end) for rig in rigs]
        assert faults[0] == faults[1], f"call {k}: run_until({end})"
        ref, fast = (_state(rig) for rig in rigs)
        assert fast == ref, f"after call {k}: run_until({end})"
    if record:
        assert rigs[1].runtime.events("apply") == rigs[0].runtime.events("apply")
    else:
        assert rigs[0].runtime.trace == rigs[1].runtime.trace == []


@pytest.mark.parametrize("kind", RUNTIMES)
def test_record_false_changes_nothing_but_the_trace(
        kind: type[SimulatedRuntime] | type[FastRuntime]) -> None:
    scripts = [SensorScript("camera", 200, 200, 0, 0, 0, 0, False),
               SensorScript("range", 50, 0, 0, 3, 0, 0, True)]
    a, b = (_rig(kind, scripts, [(50, 0, 0)], record=r, start=0.0) for r in (True, False))
    for k in range(1, 200):
        a.runtime.run_until(k * 0.05 + 1e-9)
        b.runtime.run_until(k * 0.05 + 1e-9)
    sa, sb = _state(a), _state(b)
    assert sa.pop("trace") and sb.pop("trace") == []
    assert sa == sb


def test_the_published_example_gives_the_reference_trace() -> None:
    """The SimulatedRuntime docstring's example, on both (busy drop included)."""
    traces = []
    for kind in RUNTIMES:
        rt = kind(WorldModeler(), [ScriptedSensor(SensorScript("laser", 10, 1, 0, 0, 0, 0, False)),
                                   ScriptedSensor(SensorScript("camera", 20, 25, 0, 0, 0, 0,
                                                               False))])
        rt.run_for(0.03)
        traces.append([str(e) for e in rt.trace])
    assert traces[0] == traces[1]
    assert "0.020 drop    camera (busy until 0.025)" in traces[1]


def test_wrappers_put_on_instances_are_called() -> None:
    """``mapfocus bench sim`` times sensors, modelers and entities by wrapping
    methods on the instances after the runtime is built: the fast runtime
    must look them up at every call, as the reference does."""
    counts = []
    for kind in RUNTIMES:
        rig = _rig(kind, [SensorScript("range", 50, 0, 0, 0, 0, 0, False)], [(50, 0, 0)],
                   record=False, start=0.0)
        calls: dict[str, int] = {"read": 0, "interpret": 0, "apply": 0, "step": 0}

        def counted(name: str, method: Callable[..., Any],
                    calls: dict[str, int] = calls) -> Callable[..., Any]:
            def wrapper(*args: Any) -> Any:
                calls[name] += 1
                return method(*args)
            return wrapper

        sensor, watcher = rig.sensors[0], rig.watchers[0]
        for obj, name in ((sensor, "read"), (sensor, "interpret"), (rig.modeler, "apply"),
                          (watcher, "step")):
            setattr(obj, name, counted(name, getattr(obj, name)))
        rig.runtime.run_until(1.0 + 1e-9)
        counts.append(calls)
    assert counts[0] == counts[1] == {"read": 21, "interpret": 21, "apply": 21, "step": 21}


@pytest.mark.parametrize("kind", RUNTIMES)
def test_both_refuse_the_same_schedules(
        kind: type[SimulatedRuntime] | type[FastRuntime]) -> None:
    with pytest.raises(ScheduleError, match="period"):
        kind(WorldModeler(), [ScriptedSensor(SensorScript("s", 0, 0, 0, 0, 0, 0, False))])
    rt = kind(WorldModeler(), [], start=1.0)
    with pytest.raises(ScheduleError, match="back in time"):
        rt.run_until(0.5)


def test_a_snapshot_handed_again_is_the_model_as_it_is() -> None:
    """The fast runtime hands ``interpret`` its last snapshot again while the
    model's version is unchanged; what a sensor sees is what a new snapshot shows."""
    seen: list[tuple[int, tuple[WorldObject, ...], tuple[WorldObject, ...]]] = []

    @dataclass
    class Looker:
        modeler: WorldModeler
        name: str = "looker"
        period: float = 0.05
        latency: float = 0.0

        def read(self, t: float) -> Any:
            return t

        def interpret(self, reading: Any, world: Snapshot, t: float) -> Iterable[Op]:
            fresh = self.modeler.view.snapshot()
            seen.append((world.version, world.serial(), fresh.serial()))
            return [] if round(t * 20) % 3 else [Upsert(WorldObject("o", "item", timestamp=t))]

    wm = WorldModeler()
    FastRuntime(wm, [Looker(wm)], record=False).run_until(2.0)
    assert len(seen) == 40
    assert all(mine == fresh for _, mine, fresh in seen)
    assert len({v for v, _, _ in seen}) == 14  # a write every third scan: snapshots reused


# -- whole runs ------------------------------------------------------------------------
def _digest(scenario: Any, runtime: type[SimulatedRuntime] | type[FastRuntime],
            limit: float) -> str:
    """``run_scenario``'s trace digest, its loop written out with ``runtime``
    as every robot's runtime (as ``mapfocus bench sim`` writes it out)."""
    from mapfocus.robot.team import Team, TeamOptions
    from mapfocus.sim.run import _header, _Loop, _Trace, load_team_rules
    from mapfocus.sim.world import SimWorld

    def factory(modeler: WorldModeler, sensors: Sequence[SensorProcessor],
                entities: Sequence[PeriodicEntity]) -> Runtime:
        return runtime(modeler, sensors, entities, record=False)

    world = SimWorld(scenario)
    team = Team.build(load_team_rules(scenario), world, seed=scenario.seed,
                      options=TeamOptions.for_scenario(scenario), runtime_factory=factory)
    assert all(type(m.runtime) is runtime for m in team.members.values())
    trace = _Trace(None)
    trace.write(_header(scenario, world, limit))  # as run_scenario's header: the limit used
    loop = _Loop(team, world, trace)
    while not world.complete and world.now < limit - scenario.dt * 1e-6:
        loop.step()
    return trace.digest.hexdigest()


@pytest.mark.slow
def test_the_shipped_scenario_gives_the_same_trace_on_both_runtimes() -> None:
    # Only the runtime swapped (tests/test_engines.py swaps whole engines, at more seeds).
    from mapfocus.lang.scenario import load_scenario
    from mapfocus.sim.run import run_scenario

    sc = load_scenario("scenarios/foraging.yaml").with_overrides(robots=4, seed=2)
    ref = _digest(sc, SimulatedRuntime, 40.0)
    assert _digest(sc, FastRuntime, 40.0) == ref
    assert run_scenario(sc, time_limit=40.0).trace_sha256 == ref  # the loop is run_scenario's


# -- the model's fast paths against their former code ----------------------------------
def _former_camera_interpret(camera: Camera, reading: Frame, world: Snapshot,
                             t: float) -> list[Op]:
    """Camera.interpret as it was before its fast path (the oracle)."""
    ops: list[Op] = [Upsert(WorldObject(s.id, s.type, s.location, s.attributes, timestamp=t,
                                        source="sensor:camera")) for s in reading.seen]
    forget = camera.spec.forget
    if not forget:
        return ops
    seen = {s.id for s in reading.seen}
    for oid in sorted(world):
        obj = world[oid]
        if obj.type in forget and oid not in seen and isinstance(obj.location, Point) \
                and camera._view(reading.pose, reading.heading, obj.location):
            ops.append(Delete(oid, missing_ok=True))
    return ops


def _former_range_interpret(ring: RangeScanners, reading: Scan, world: Snapshot,
                            t: float) -> list[Op]:
    """RangeScanners.interpret (rays) as it was before its fast path (the oracle)."""
    ops: list[Op] = []
    for k, (angle, d) in enumerate(reading.rays):
        oid = f"{ring.owner}:range{k}"
        if math.isinf(d):
            if oid in world:
                ops.append(Delete(oid, missing_ok=True))
            continue
        reach = ring.radius + d
        where = Point(reading.pose.x + reach * math.cos(angle),
                      reading.pose.y + reach * math.sin(angle))
        ops.append(Upsert(WorldObject(oid, "obstacle", where, {"radius": 0.0},
                                      timestamp=t, source="sensor:range")))
    return ops


coords = st.floats(-5, 5, allow_nan=False)
world_objects = st.lists(
    st.builds(lambda i, kind, x, y, ew: WorldObject(f"{kind}-{i}", kind,
                                                    EVERYWHERE if ew else Point(x, y)),
              st.integers(0, 30), st.sampled_from(["item", "item", "robot", "home"]),
              coords, coords, st.booleans()),
    max_size=25, unique_by=lambda o: o.id)


@settings(max_examples=200, deadline=None)
@given(objs=world_objects, pose=st.tuples(coords, coords), heading=st.floats(-4, 4),
       seen_ids=st.sets(st.integers(0, 30), max_size=6),
       forget=st.sampled_from([("item",), ("item", "robot"), ()]))
def test_the_camera_forgets_what_it_forgot(objs: list[WorldObject], pose: tuple[float, float],
                                           heading: float, seen_ids: set[int],
                                           forget: tuple[str, ...]) -> None:
    calls: list[list[Point]] = [[], []]
    ops = []
    for k in (0, 1):
        spec = CameraSpec(range=3.0, fov=math.radians(120), forget=forget)

        def view(p: Point, h: float, where: Point, k: int = k, spec: CameraSpec = spec) -> bool:
            calls[k].append(where)  # the view is called the same way, in the same order
            return spec.sees(p, h, where)

        camera = Camera(spec, lambda t: None, view=view)
        frame = Frame(Point(*pose), heading, tuple(
            Sighting("item", f"item-{i}", Point(i / 10, 0.5), {"held_by": None})
            for i in sorted(seen_ids)))
        world = Snapshot({o.id: o for o in objs}, 3)
        ops.append(camera.interpret(frame, world, 1.5) if k else
                   _former_camera_interpret(camera, frame, world, 1.5))
    assert ops[1] == ops[0]
    assert calls[1] == calls[0]


@settings(max_examples=200, deadline=None)
@given(rays=st.lists(st.tuples(st.floats(-4, 4), st.sampled_from([math.inf, 0.0, 0.3, 0.77])),
                     max_size=14),
       present=st.sets(st.integers(0, 14)), pose=st.tuples(coords, coords),
       owner=st.sampled_from(["r1", "r2"]))
def test_the_range_scanners_write_what_they_wrote(rays: list[tuple[float, float]],
                                                  present: set[int], pose: tuple[float, float],
                                                  owner: str) -> None:
    ring = RangeScanners("r1", lambda t: None, period=0.05, radius=0.25)
    ring.interpret(Scan(Point(0, 0), ((0.0, 1.0),) * 20), Snapshot({}, 0), 0.0)  # ids cached
    ring.owner = owner  # a new owner: new ids
    world = Snapshot({f"{owner}:range{k}": WorldObject(f"{owner}:range{k}", "obstacle")
                      for k in present}, 1)
    scan = Scan(Point(*pose), tuple(rays))
    assert ring.interpret(scan, world, 2.0) == _former_range_interpret(ring, scan, world, 2.0)


def test_snapshot_membership_and_get_answer_as_a_mapping_does() -> None:
    snap = Snapshot({"a": WorldObject("a", "item")}, 1)
    assert "a" in snap and "b" not in snap and 3 not in snap
    assert snap.get("a") is snap["a"] and snap.get("b") is None and snap.get("b", 7) == 7
    with pytest.raises(TypeError):
        [] in snap  # noqa: B015 - unhashable, as for any mapping
    with pytest.raises(MapFocusError):
        snap.version = 2  # type: ignore[misc]


def test_column_views_are_read_only_and_follow_the_table_as_it_grows() -> None:
    wm = WorldModeler()
    wm.apply([Insert(WorldObject(f"i{k}", "item", Point(k, 1))) for k in range(100)])
    wm.apply([Upsert(WorldObject("i3", "item", Point(3, 2))), Update(WorldObject("i4", "item")),
              Delete("i5")])
    with wm.view.reading() as cols:
        (table,) = cols.tables()
        b = table.batch()
        assert table.capacity == 128 and table.n == len(b.x) == 100
        assert b.y[3] == 2.0 and math.isnan(b.x[4]) and math.isnan(b.x[5])
        assert table.versions()[3] == 101 and table.versions()[4] == 102
        assert not table.alive()[5] and table.alive()[6]
        assert b.objects is b.objects and [o.id for o in b.objects if o][:3] == ["i0", "i1", "i2"]
        for column in (b.x, b.y, b.z, b.timestamp, table.versions(), table.alive()):
            assert not column.flags.writeable
            with pytest.raises(ValueError):
                column[0] = 0
        np.testing.assert_array_equal(table.batch(np.array([6, 3])).y, [1.0, 2.0])


def test_an_upsert_that_changes_the_type_moves_the_row() -> None:
    wm = WorldModeler()
    wm.apply([Upsert(WorldObject("x", "item", Point(1, 1)))])
    assert wm.apply([Upsert(WorldObject("x", "robot", Point(2, 2)))]) == 2
    with wm.view.reading() as cols:
        tables = {t.type: t for t in cols.tables()}
        assert len(tables["item"]) == 0 and len(tables["robot"]) == 1
    assert [c.kind for c in wm.view.changes_since(0)] == ["insert", "update"]


# -- the World Modeler's fast paths against its documented semantics -------------------
op_ids = st.sampled_from(["a", "b", "c", "d"])
op_objects = st.builds(lambda i, kind, x, ew: WorldObject(
                           i, kind, EVERYWHERE if ew else Point(x, 1),
                           {"n": 1} if kind == "obstacle" else {}),
                       op_ids, st.sampled_from(["item", "item", "obstacle", "robot"]),
                       st.integers(-3, 3), st.booleans())
operations = st.one_of(st.builds(Insert, op_objects), st.builds(Update, op_objects),
                       st.builds(Upsert, op_objects), st.builds(Upsert, op_objects),
                       st.builds(Delete, op_ids, st.booleans()))


def _expected(model: dict[str, WorldObject], batch: list[Op],
              types: TypeRegistry | None) -> tuple[str | None, list[tuple[str, WorldObject]]]:
    """What ``apply(batch)`` must do, as the World Modeler's docstrings say:
    the refusal (exception name) or the changes, written into ``model``."""
    present = dict.fromkeys(model, True)
    for op in batch:
        oid = op.object_id if isinstance(op, Delete) else op.obj.id
        exists = present.get(oid, False)
        if isinstance(op, Delete):
            if not exists and not op.missing_ok:
                return "ObjectNotFoundError", []
            present[oid] = False
            continue
        if types is not None and types.problems(op.obj):
            return "UnknownTypeError", []
        if isinstance(op, Update) and not exists:
            return "ObjectNotFoundError", []
        if isinstance(op, Insert) and exists:
            return "DuplicateObjectError", []
        present[oid] = True
    changes: list[tuple[str, WorldObject]] = []
    for op in batch:
        if isinstance(op, Delete):
            if op.object_id in model:
                changes.append(("delete", model.pop(op.object_id)))
            continue
        changes.append(("update" if op.obj.id in model else "insert", op.obj))
        model[op.obj.id] = op.obj
    return None, changes


@settings(max_examples=200, deadline=None)
@given(batches=st.lists(st.lists(operations, max_size=6), max_size=12), typed=st.booleans(),
       snapshot_every=st.sampled_from([0, 1, 2]))
def test_the_world_modeler_writes_what_its_documentation_says(
        batches: list[list[Op]], typed: bool, snapshot_every: int) -> None:
    types = _types() if typed else None  # typed: robots are unknown, obstacles need a point
    wm = WorldModeler(types=types)
    model: dict[str, WorldObject] = {}
    last_write: dict[str, int] = {}
    snaps: list[tuple[Snapshot, tuple[WorldObject, ...]]] = []
    for k, batch in enumerate(batches):
        before = wm.view.version
        refusal, changes = _expected(model, batch, types)
        try:
            version = wm.apply(batch)
        except MapFocusError as exc:
            assert type(exc).__name__ == refusal, batch
            assert wm.view.version == before
            continue
        assert refusal is None, batch
        assert version == wm.view.version == before + len(changes)
        got = [(c.kind, c.obj) for c in wm.view.changes_since(before)]
        assert got == changes
        for c in wm.view.changes_since(before):
            last_write[c.obj.id] = c.version
        if snapshot_every and k % snapshot_every == 0:
            snap = wm.view.snapshot()
            snaps.append((snap, snap.serial()))
        assert wm.view.snapshot().serial() == tuple(model.values())
        with wm.view.reading() as cols:
            rows = {}
            for table in cols.tables():
                b, alive, versions = table.batch(), table.alive(), table.versions()
                for r in range(table.n):
                    obj = b.objects[r]
                    assert (obj is not None) == bool(alive[r])
                    if obj is None:
                        assert math.isnan(b.x[r]) and math.isnan(b.timestamp[r])
                        continue
                    assert obj.type == table.type and obj.id not in rows
                    rows[obj.id] = obj
                    assert versions[r] == last_write[obj.id]
                    assert b.timestamp[r] == obj.timestamp
                    if isinstance(obj.location, Point):
                        assert (b.x[r], b.y[r], b.z[r]) == tuple(obj.location)
                        # The grid files every row in its cell, and only there.
                        cell = table.cell_size
                        near = table.rows_near(b.x[r], b.y[r], 0.0).tolist()
                        assert r in near
                        assert all(math.floor(b.x[q] / cell) == math.floor(b.x[r] / cell)
                                   and math.floor(b.y[q] / cell) == math.floor(b.y[r] / cell)
                                   for q in near)
                    else:
                        assert math.isnan(b.x[r])
            assert rows == model
    for snap, serial in snaps:  # every snapshot still shows its own version
        assert snap.serial() == serial
