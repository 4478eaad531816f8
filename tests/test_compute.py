"""The cost of deliberation (issue 16, point 1): what each kind of work is
charged, the one processor every robot's mind shares, both engines alike,
free computation unchanged, and the ``compute:`` section's mistakes."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from py_trees.common import Status

from mapfocus.cli import main
from mapfocus.diagnostics import Diagnostics, Mark
from mapfocus.errors import ConfigError
from mapfocus.experiments.bundle import bundle_scenario
from mapfocus.experiments.overrides import RawValue, parse_override
from mapfocus.experiments.sweep import plan
from mapfocus.lang.compute import DEFAULT_COSTS, WORK_KINDS, ComputeCosts, Work
from mapfocus.lang.conditions import MapView, WorkCounter, compile_condition
from mapfocus.lang.exprparams import BoundExpr
from mapfocus.lang.rules import RuleSet, load_rules
from mapfocus.lang.scenario import Scenario, load_scenario
from mapfocus.lang.selector import SelectorFSA
from mapfocus.model.focusedmap import FocusedMap
from mapfocus.model.messages import Message
from mapfocus.model.modeler import Insert, WorldModeler
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import EVERYWHERE, Point
from mapfocus.model.worldobject import WorldObject
from mapfocus.robot.actions import MoveToNearest, RobotContext
from mapfocus.robot.compiler import ConditionLeaf, CountedConditionLeaf, RobotView, condition_leaf
from mapfocus.robot.compute import MeteredFocuser, MeteredSensor, Processor, metered_sensors
from mapfocus.sim.kinematic import RobotSpec, ScriptedWorld
from mapfocus.sim.run import run_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = str(ROOT / "scenarios" / "foraging.yaml")


@pytest.fixture(scope="module")
def rules() -> RuleSet:
    return load_rules(ROOT / "rules" / "foraging.yaml")


def _ctx(work: Work | None) -> tuple[RobotContext, FocusedMap]:
    world = ScriptedWorld(items={}, robots=[RobotSpec("r0", (0.0, 0.0))], seed=1)
    fm = FocusedMap()
    ctx = RobotContext("r0", world.robot("r0"), fm, np.random.default_rng(0), work=work)
    return ctx, fm


def _items(fm: FocusedMap, n: int, x0: float = 5.0, prefix: str = "i") -> list[WorldObject]:
    objs = [WorldObject(f"{prefix}{k:02d}", "item", Point(x0 + k, 0.0)) for k in range(n)]
    for o in objs:
        fm._insert(o)
    return objs


# -- the kinds and their prices ---------------------------------------------------------------
def test_every_kind_has_a_default_of_one_unit() -> None:
    assert WORK_KINDS == ("condition", "object", "game_evaluation", "game_comparison",
                          "message", "focus_object")
    assert DEFAULT_COSTS.as_dict() == dict.fromkeys(WORK_KINDS, 1.0)
    w = Work(1, 2, 3, 4, 5, 6)
    assert w.as_dict() == dict(zip(WORK_KINDS, range(1, 7), strict=True))
    assert ComputeCosts(focus_object=0.5, message=2).price(w) == 1 + 2 + 3 + 4 + 10 + 3


def test_a_bad_cost_is_refused_by_name() -> None:
    with pytest.raises(ValueError, match="did you mean 'object'"):
        ComputeCosts.from_mapping({"objet": 1})
    for bad in (-1, math.nan, math.inf, True, "1"):
        with pytest.raises(ValueError, match="expected a finite number >= 0"):
            ComputeCosts.from_mapping({"object": bad})  # type: ignore[dict-item]


# -- tree conditions: what reference-order evaluation examines, kept results too --------------
@pytest.mark.parametrize(("text", "objects"), [
    ("any item where distance < 0.3", 8),       # none is near: all 8 are examined
    ("any item where distance > 5.5", 2),       # i00 at 5 m fails, i01 at 6 m decides
    ("count item > 2", 0),                      # no where: no candidate is examined
    ("any item where held_by == none", 1),      # a pure condition: its result is kept
])
def test_a_condition_leaf_charges_what_reference_evaluation_examines(
        rules: RuleSet, text: str, objects: int) -> None:
    work = Work()
    ctx, fm = _ctx(work)
    objs = _items(fm, 8)
    condition = compile_condition(text, origin=Mark("<test>"), types=rules.types,
                                  diagnostics=Diagnostics())
    assert condition is not None
    leaf = condition_leaf(text, condition, RobotView(ctx))
    assert isinstance(leaf, CountedConditionLeaf)
    reference = WorkCounter()
    expected = condition.test(MapView(objs, RobotState("r0", Point(0.0, 0.0))), reference)
    assert (reference.conditions, reference.objects) == (1, objects)
    for tick in range(1, 4):  # the second and third ticks may reuse a kept result
        leaf.tick_once()
        assert leaf.status == (Status.SUCCESS if expected else Status.FAILURE)
        assert (work.conditions, work.objects) == (tick, tick * objects)


class _Spy:
    """A condition that counts its real evaluations."""

    def __init__(self, condition: Any) -> None:
        self.condition, self.evaluations = condition, 0

    def test(self, view: Any, counter: Any = None) -> bool:
        self.evaluations += 1
        return bool(self.condition.test(view, counter))


def test_a_kept_result_is_charged_and_recharged_after_a_change(rules: RuleSet) -> None:
    work = Work()
    ctx, fm = _ctx(work)
    _items(fm, 3)
    text = "any item where held_by != none"  # pure: kept while the items stand
    condition = compile_condition(text, origin=Mark("<test>"), types=rules.types,
                                  diagnostics=Diagnostics())
    assert condition is not None and condition.pure and not condition.reads_state
    leaf = condition_leaf(text, condition, RobotView(ctx))
    assert isinstance(leaf, CountedConditionLeaf)
    spy = _Spy(condition)
    leaf.condition = spy  # type: ignore[assignment]
    leaf.tick_once()
    leaf.tick_once()
    assert spy.evaluations == 1  # the second tick reused the kept result ...
    assert (work.conditions, work.objects) == (2, 6)  # ... and was charged all the same
    _items(fm, 2, x0=20.0, prefix="j")  # two more items: evaluated again over five
    leaf.tick_once()
    assert spy.evaluations == 2 and (work.conditions, work.objects) == (3, 11)


def test_free_computation_counts_nothing_in_the_tree(rules: RuleSet) -> None:
    ctx, fm = _ctx(None)
    _items(fm, 4)
    condition = compile_condition("any item where distance < 0.3", origin=Mark("<test>"),
                                  types=rules.types, diagnostics=Diagnostics())
    assert condition is not None
    leaf = condition_leaf("c", condition, RobotView(ctx))
    assert type(leaf) is ConditionLeaf  # the plain leaf: no counting at all
    leaf.tick_once()
    assert leaf.status == Status.FAILURE


# -- selections in actions ---------------------------------------------------------------------
def test_selections_in_actions_charge_every_object_examined(rules: RuleSet) -> None:
    work = Work()
    ctx, fm = _ctx(work)
    _items(fm, 5)
    MoveToNearest("go", ctx, type="item").tick_once()
    assert (work.conditions, work.objects) == (0, 5)
    expr = compile_condition("nearest item where held_by == none", origin=Mark("<test>"),
                             types=rules.types, diagnostics=Diagnostics(), expect=None)
    assert expr is not None
    assert BoundExpr(expr, RobotView(ctx), work).value() == "i00"
    assert (work.conditions, work.objects) == (1, 10)


# -- the Selector and its game: Decision.work split by kind -------------------------------------
def test_a_decision_tallies_its_work_by_kind_and_its_total_is_unchanged(rules: RuleSet) -> None:
    assert rules.selector is not None
    call = WorldObject("msg:r9#1", "communication", EVERYWHERE,
                       {"kind": "help_call", "sender": "r9", "addressee": "*",
                        "call": "r9/1", "position": (5.0, 5.0)}, timestamp=1.0)
    me = RobotState("r1", Point(4.5, 5.0), time=2.0)
    sizes = {}
    for mates in (1, 4, 12):
        seen = [call] + [WorldObject(f"m{k:02d}", "robot", Point(9, k / 2)) for k in range(mates)]
        d = SelectorFSA(rules.selector, counter_factory=WorkCounter).decide(MapView(seen, me))
        t = d.tally()
        assert t.total == d.work and t.evaluations == mates + 1  # players x 1 option
        assert d.work_choices == (d.choice_objects + d.choice_conditions
                                  + d.choice_evaluations + d.choice_comparisons)
        sizes[mates] = t.evaluations + t.comparisons
    # greedy over n = players x options pairs: n + n ceil(log2 n) + scanned, super-linear
    assert sizes[12] / 13 > sizes[4] / 5 > sizes[1] / 2


# -- messages and the Focuser ----------------------------------------------------------------------
class _Radio:
    name, period, latency = "radio", 0.05, 0.0

    def read(self, t: float) -> tuple[Message, ...]:
        return ()

    def interpret(self, reading: Any, world: Any, t: float) -> list[Any]:
        return []


def test_every_message_taken_in_is_charged_once() -> None:
    work = Work()
    other = _Radio()
    other.name = "camera"
    radio, camera = metered_sensors([_Radio(), other], work)
    assert isinstance(radio, MeteredSensor) and camera is other  # only the radio is metered
    radio.interpret(("m1", "m2", "m3"), None, 0.0)  # type: ignore[arg-type]
    radio.interpret((), None, 0.05)  # type: ignore[arg-type]
    assert (work.messages, radio.name, radio.period) == (3, "radio", 0.05)


class _Entity:
    name, period = "focuser", 0.05

    def __init__(self) -> None:
        self.steps: list[float] = []

    def step(self, t: float) -> None:
        self.steps.append(t)


@pytest.mark.parametrize("focus_on", [True, False])
def test_the_focuser_charges_the_world_model_per_pass_with_focus_on_only(focus_on: bool) -> None:
    wm = WorldModeler()
    wm.apply([Insert(WorldObject(f"o{k}", "item", Point(k, 0))) for k in range(7)])
    work, inner = Work(), _Entity()
    entity = MeteredFocuser(inner, wm.view, work, focus_on=focus_on)
    for k in range(3):
        entity.step(k * 0.05)
    assert inner.steps == [0.0, 0.05, 0.1]  # every pass still runs
    assert work.focus_objects == (3 * 7 if focus_on else 0)


# -- the processor model ---------------------------------------------------------------------------
def _latency(background: list[int], price: float, rate: float = 2.0, dt: float = 0.05,
             schedule: str = "priority") -> tuple[float | None, float]:
    """Start a decision of ``price`` units at 0 and step, charging ``background[k]``
    focus units before step k+1; (commit time or None, debt left)."""
    work = Work()
    p = Processor(rate, DEFAULT_COSTS, work, schedule)
    p.advance(0.0)
    p.start(0.0, Work(conditions=int(price)))
    for k, units in enumerate(background, start=1):
        work.focus_objects += int(units)
        t = round(k * dt, 9)
        p.advance(t)
        if p.ready(t):
            p.commit(t)
            return t, p.debt
    return None, p.debt


def test_without_background_a_decision_takes_its_work_over_the_rate() -> None:
    done, debt = _latency([0] * 100, price=3)
    assert done == 1.5 and debt == 0  # t + work / rate, the Selector-only model


def test_background_work_is_paid_first_and_delays_the_decision() -> None:
    # one unit per step of 0.05 s at rate 2 (0.1 units per step): the background
    # takes all the capacity, so the decision waits, and the debt grows
    done, debt = _latency([1] * 40, price=3)
    assert done is None and debt == pytest.approx(40 - 0.1 * 40)
    # 2 units once, at the first step: the decision is 1 s later
    done, debt = _latency([2] + [0] * 100, price=3)
    assert done == pytest.approx(2.5) and debt == 0


def test_shared_never_starves_the_decision_and_conserves_work() -> None:
    # the same overload, shared: the decision gets half of the 0.1 units per
    # step, so its 3 units take 60 steps (twice as long as on an idle processor)
    done, debt = _latency([1] * 100, price=3, schedule="shared")
    assert done == pytest.approx(3.0) and debt == pytest.approx(60 - 0.05 * 60)
    # 2 units once: both threads share until the debt is paid; 5 units in all
    # at 2 units/s, done at 2.5 s as with priority (the processor never idles)
    done, debt = _latency([2] + [0] * 100, price=3, schedule="shared")
    assert done == pytest.approx(2.5) and debt == 0
    # a light load is absorbed: with 0.02 units a step, the decision gets the rest
    done, _ = _latency([0] * 100, price=3, schedule="shared")
    assert done == pytest.approx(1.5)


def test_a_shared_debt_is_paid_beside_the_next_decision() -> None:
    work = Work()
    p = Processor(2.0, DEFAULT_COSTS, work)  # shared, the default
    p.advance(0.0)
    work.messages += 5  # 5 units before 0.5 s: no decision wants any, 1 is paid
    p.advance(0.5)
    assert p.debt == 4.0
    assert p.start(0.5, Work(objects=1)) == 1.0
    p.advance(1.0)      # half each: 0.5 to the debt, 0.5 to the decision
    assert not p.ready(1.0) and p.debt == 3.5 and p.done == 1.25
    p.advance(3.0)
    assert p.debt == 0 and p.done == 3.0 and p.ready(3.0)


def test_a_debt_is_carried_into_the_next_decision() -> None:
    work = Work()
    p = Processor(2.0, DEFAULT_COSTS, work, "priority")
    p.advance(0.0)
    work.messages += 5  # 5 units arrive before 0.5 s, 1 is paid by then
    p.advance(0.5)
    assert p.debt == 4.0
    assert p.start(0.5, Work(objects=1)) == 1.0  # without more background: 0.5 s
    p.advance(1.0)                   # but the 4 units owed are paid first
    assert not p.ready(1.0) and p.debt == 3.0 and p.done == 1.5
    p.advance(3.0)
    assert p.debt == 0 and p.done == 3.0 and p.ready(3.0)


# -- whole runs: both engines alike, free runs unchanged -----------------------------------------
def _run(engine: str, **overrides: Any) -> dict[str, Any]:
    sc = load_scenario(SCENARIO).with_overrides(robots=4, seed=1, **overrides)
    return run_scenario(sc, time_limit=60.0, engine=engine).summary()


def test_both_engines_give_one_trace_and_one_work_tally_under_a_rate() -> None:
    fast, ref = (_run(e, compute_rate=2.0) for e in ("fast", "reference"))
    kinds = [f"work_{k}" for k in WORK_KINDS]
    assert {k: fast[k] for k in kinds} == {k: ref[k] for k in kinds}
    assert fast["trace_sha256"] == ref["trace_sha256"]
    assert fast["work_focus_object"] > 0 and fast["work_condition"] > 0
    assert fast["decision_latency_max_s"] == ref["decision_latency_max_s"] >= 1.5


def test_a_free_run_counts_nothing_and_a_huge_rate_changes_no_behaviour() -> None:
    sc = load_scenario(SCENARIO).with_overrides(robots=4, seed=1)
    free = run_scenario(sc, time_limit=15.0).summary()
    assert not any(k.startswith("work_") or k.startswith("decision_latency") for k in free)
    # at 1e12 units/s every decision is done at once: the same trace as free,
    # while every kind is counted (how the work per robot-second is measured)
    huge = run_scenario(sc.with_overrides(compute_rate=1e12), time_limit=15.0).summary()
    assert huge["trace_sha256"] == free["trace_sha256"]
    assert huge["decision_latency_max_s"] == 0.0 and huge["work_focus_object"] > 0
    off = run_scenario(sc.with_overrides(compute_rate=1e12, focus=False),
                       time_limit=15.0).summary()
    assert off["work_focus_object"] == 0  # focus off: IsLocal always true, nothing evaluated


def test_the_run_command_reports_the_work_by_kind(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", SCENARIO, "--robots", "2", "--compute-rate", "5", "--time-limit", "3",
                 "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["compute_rate"] == 5.0
    assert {f"work_{k}" for k in WORK_KINDS} <= set(summary)
    assert summary["work_units"] == sum(summary[f"work_{k}"] for k in WORK_KINDS)
    assert summary["decisions_committed"] > 0 and summary["decision_pending_max_s"] >= 0
    assert main(["run", SCENARIO, "--robots", "2", "--compute-rate", "5", "--time-limit", "1"]
                ) == 0
    assert " decisions, latency " in capsys.readouterr().out  # the text summary says it too


# -- the compute: section and its overrides --------------------------------------------------------
def _scenario_text(compute: str) -> str:
    text = Path(SCENARIO).read_text().replace("rules: ../rules", f"rules: {ROOT}/rules")
    return text.replace("\nfocus:", f"\ncompute: {compute}\nfocus:", 1)


@pytest.mark.parametrize(("compute", "code", "key"), [
    ("{rate: -2}", "compute-rate", "compute.rate"),
    ("{rate: .nan}", "compute-rate", "compute.rate"),
    ("{rate: 2, costs: {message: -1}}", "compute-cost", "compute.costs.message"),
    ("{rate: 2, costs: {object: fast}}", "compute-cost", "compute.costs.object"),
    ("{rate: 2, costs: {focus: 1}}", "unknown-key", "compute.costs.focus"),
])
def test_bad_compute_values_are_located(tmp_path: Path, compute: str, code: str,
                                        key: str) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(_scenario_text(compute))
    with pytest.raises(ConfigError) as err:
        load_scenario(str(path))
    (d,) = err.value.diagnostics
    assert (d.code, d.key_path) == (code, key) and d.mark.path == str(path)
    assert d.mark.line == _scenario_text(compute).splitlines().index(
        f"compute: {compute}") + 1


def test_the_section_declares_the_rate_and_the_costs(tmp_path: Path) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(_scenario_text("{rate: 2, costs: {object: 0.5, focus_object: 0}}"))
    sc = load_scenario(str(path))
    assert sc.compute.rate == 2.0
    assert sc.compute.costs == ComputeCosts(object=0.5, focus_object=0.0)
    assert load_scenario(SCENARIO).compute.rate is None  # free computation, the default
    # --compute-rate keeps the declared costs
    assert sc.with_overrides(compute_rate=4).compute.costs.object == 0.5


def test_a_cost_is_an_override_of_its_own_typed_as_a_number() -> None:
    sc = load_scenario(SCENARIO)
    assert parse_override("compute_costs.object", "0.25", sc) == 0.25
    with pytest.raises(ValueError, match=r"compute_costs\.object=cheap: expected a finite number"):
        parse_override("compute_costs.object", "cheap", sc)
    assert sc.with_overrides(compute_costs={"message": 3}).compute.costs.message == 3.0
    with pytest.raises(ValueError, match="expected a finite number >= 0"):
        sc.with_overrides(compute_costs={"message": -3})
    tasks = plan(bundle_scenario(SCENARIO), team_sizes=[2], seeds=[1],
                 extra={"compute_rate": RawValue("2")},
                 vary={"compute_costs.object": [RawValue("0.5"), RawValue("2")]})
    assert [t.params.extra["compute_costs.object"] for t in tasks] == [0.5, 2.0]
    with pytest.raises(ValueError, match=r"compute_costs\.object=x: expected a finite number"):
        plan(bundle_scenario(SCENARIO), team_sizes=[2], seeds=[1],
             vary={"compute_costs.object": [RawValue("x")]})


def test_free_computation_is_a_scenario_default() -> None:
    assert Scenario("s").compute.rate is None and Scenario("s").compute.costs == DEFAULT_COSTS


@pytest.mark.parametrize(("override", "message"), [
    ("--set=compute_costs.objet=1", "compute cost 'objet': no such kind of work "
                                    "(did you mean 'object'?)"),
    ("--set=compute_costs.object=-1", "compute cost object=-1.0: expected a finite number >= 0"),
    ("--vary=compute_costs.object=a", "compute_costs.object=a: expected a finite number"),
])
def test_a_bad_cost_override_is_a_one_line_usage_error(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], override: str, message: str) -> None:
    db = tmp_path / "x.db"
    assert main(["experiment", SCENARIO, "--team-sizes", "2", "--seeds", "1", override,
                 "--db", str(db)]) == 2
    assert capsys.readouterr().err == f"mapfocus experiment: error: {message}\n"
    assert not db.exists()  # refused before anything ran


def test_the_schedule_is_declared_checked_and_overridable(tmp_path: Path) -> None:
    """``compute.schedule``: shared (the default) or priority, a located error
    otherwise; ``--set compute_schedule=priority`` reaches it, typed."""
    from mapfocus.errors import ConfigError

    assert Scenario("s").compute.schedule == "shared"
    text = Path(SCENARIO).read_text(encoding="utf-8").replace(
        "robot_types:", "compute: {rate: 10, schedule: fair}\n\nrobot_types:", 1)
    bad = tmp_path / "s.yaml"
    bad.write_text(text.replace("../rules/", str(Path(SCENARIO).parent.parent / "rules") + "/"),
                   encoding="utf-8")
    with pytest.raises(ConfigError) as err:
        load_scenario(bad)
    assert [d.format() for d in err.value.diagnostics] == [
        f"{bad}:{text.splitlines().index('compute: {rate: 10, schedule: fair}') + 1}:31: "
        "error[enum]: expected one of 'shared', 'priority', got 'fair' (at compute.schedule)"]
    sc = load_scenario(SCENARIO).with_overrides(compute_rate=5.0, compute_schedule="priority")
    assert sc.compute.schedule == "priority"
    with pytest.raises(ValueError, match="compute_schedule must be one of shared, priority"):
        load_scenario(SCENARIO).with_overrides(compute_schedule="fair")
    tasks = plan(bundle_scenario(SCENARIO), team_sizes=[2], seeds=[1],
                 extra={"compute_schedule": RawValue("priority")})
    assert tasks[0].params.extra == {"compute_schedule": "priority"}


def test_under_overload_shared_decides_where_priority_starves() -> None:
    """At 30 units/s a focused robot's background work (its Focuser at
    uniform costs) exceeds its processor: with priority its decisions stop
    coming; shared, they keep coming, slower."""
    runs = {sch: run_scenario(load_scenario(SCENARIO).with_overrides(
        robots=4, seed=1, compute_rate=30.0, compute_schedule=sch),
        time_limit=30.0).summary() for sch in ("priority", "shared")}
    assert runs["priority"]["decision_pending_max_s"] > 25.0
    assert runs["shared"]["decisions_committed"] > 5 * runs["priority"]["decisions_committed"]
    assert runs["shared"]["decision_pending_max_s"] < 5.0
