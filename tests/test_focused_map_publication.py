"""The focused map publishes whole passes; listeners cannot break it; full_pass repairs it.

The threaded stress test (tests/test_threaded_stress.py) shows that readers
in other threads never see half a pass; these are the single-threaded
rules behind it: what a pass does to the map, what a listener sees and what
happens when one raises, and how :meth:`MapFocuser.full_pass` repairs a map
that was written behind the focuser's back.
"""

from __future__ import annotations

import logging

import pytest

from mapfocus.errors import DuplicateObjectError, ObjectNotFoundError
from mapfocus.focus.config import FocusConfig
from mapfocus.focus.focuser import MapFocuser
from mapfocus.focus.metrics import FunctionMetric, Radius
from mapfocus.focus.small import FastMapFocuser
from mapfocus.model.focusedmap import FocusedMap, FocusEvent
from mapfocus.model.modeler import Upsert, WorldModeler
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import Point
from mapfocus.model.worldobject import WorldObject
from mapfocus.testing import brute_force_focus

FOCUSERS = [MapFocuser, FastMapFocuser]
CFG = FocusConfig({"item": Radius(2.0), "robot": Radius(2.0)})
STATE = RobotState("r1", Point(0.0, 0.0))


def _item(k: int, x: float = 0.0) -> WorldObject:
    return WorldObject(f"i{k}", "item", Point(x, 0.1 * k))


def _model(n: int = 10) -> WorldModeler:
    wm = WorldModeler()
    wm.apply([Upsert(_item(k)) for k in range(n)] + [Upsert(_item(99, x=9.0))])  # i99: far
    return wm


def _ids(fm: FocusedMap) -> set[str]:
    return {o.id for o in fm}


@pytest.mark.parametrize("cls", FOCUSERS)
def test_a_listener_that_raises_leaves_the_map_right(
        cls: type[MapFocuser], caplog: pytest.LogCaptureFixture) -> None:
    wm = _model()
    focuser = cls(wm.view, CFG, STATE)
    fm = focuser.focused_map
    calls: list[str] = []
    seen: list[FocusEvent] = []

    def flaky(event: FocusEvent) -> None:
        calls.append(event.obj.id)
        if len(calls) == 1:
            raise ValueError("viewer crashed")

    fm.subscribe(flaky)
    fm.subscribe(seen.append)
    with caplog.at_level(logging.ERROR, logger="mapfocus.model.focusedmap"):
        focuser.refocus()  # the listener's error does not come out of the pass
    want = {f"i{k}" for k in range(10)}
    assert _ids(fm) == want  # all 10, not 3
    assert set(calls) == want and len(seen) == 10  # every event still delivered to both
    [failure] = fm.listener_failures
    assert isinstance(failure.error, ValueError) and failure.listener is flaky
    assert failure.event.kind == "insert"
    assert "viewer crashed" in caplog.text and "the map is unaffected" in caplog.text
    # Later passes carry on from a right state, and there is nothing to repair.
    wm.apply([Upsert(_item(3, x=5.0))])  # i3 leaves
    focuser.refocus()
    assert _ids(fm) == want - {"i3"}
    stats = focuser.full_pass()
    assert (stats.inserted, stats.updated, stats.deleted) == (0, 0, 0)


@pytest.mark.parametrize("cls", FOCUSERS)
def test_full_pass_repairs_a_map_written_behind_the_focusers_back(cls: type[MapFocuser]) -> None:
    wm = _model()
    focuser = cls(wm.view, CFG, STATE)
    fm = focuser.focused_map
    focuser.refocus()
    for k in (1, 4, 7):
        fm._delete(f"i{k}")
    fm._insert(WorldObject("ghost", "item", Point(0.0, 0.0)))
    fm._update(_item(2, x=0.5))  # a value the world model never had
    stats = focuser.full_pass()
    assert _ids(fm) == brute_force_focus(wm.view.snapshot(), CFG, STATE)
    assert all(fm.get(o.id) is wm.view.get(o.id) for o in fm)
    assert (stats.inserted, stats.updated, stats.deleted) == (3, 1, 1)
    again = focuser.full_pass()
    assert (again.inserted, again.updated, again.deleted) == (0, 0, 0)


def test_both_focusers_repair_alike() -> None:
    maps = []
    for cls in FOCUSERS:
        wm = _model()
        focuser = cls(wm.view, CFG, STATE)
        focuser.refocus()
        events: list[tuple[str, str]] = []

        def record(e: FocusEvent, ev: list[tuple[str, str]] = events) -> None:
            ev.append((e.kind, e.obj.id))

        focuser.focused_map.subscribe(record)
        focuser.focused_map._delete("i5")
        focuser.focused_map._delete("i2")
        focuser.full_pass()
        maps.append((events, [o.id for o in focuser.focused_map]))
    assert maps[0] == maps[1]
    assert maps[0][0] == [("delete", "i5"), ("delete", "i2"), ("insert", "i2"), ("insert", "i5")]


@pytest.mark.parametrize("cls", FOCUSERS)
def test_a_listener_sees_the_whole_pass(cls: type[MapFocuser]) -> None:
    wm = _model()
    focuser = cls(wm.view, CFG, STATE)
    fm = focuser.focused_map
    sizes: list[int] = []
    fm.subscribe(lambda e: sizes.append(len(fm)))
    focuser.refocus()
    assert sizes == [10] * 10  # the map as the pass left it, at every event


def test_a_pass_is_one_publication() -> None:
    fm = FocusedMap()
    fm._apply((), (), [_item(1), _item(2), WorldObject("r2", "robot", Point(1.0, 0.0))])
    before = fm.snapshot()
    items_before = fm.of_type("item")
    fm._apply(["i1"], [_item(2, x=1.0)], [_item(3)])
    # What a reader took before the pass is untouched by it.
    assert sorted(before) == ["i1", "i2", "r2"] and before.version == 3
    assert [o.id for o in items_before] == ["i1", "i2"]
    assert [o.id for o in fm.of_type("item")] == ["i2", "i3"]  # the order they entered
    assert fm.get("i2") == _item(2, x=1.0)
    assert (fm.version, fm.type_version("item"), fm.type_version("robot")) == (6, 6, 3)
    assert [(c.kind, c.obj.id) for c in fm.changes_since(3)] == [
        ("delete", "i1"), ("update", "i2"), ("insert", "i3")]


def test_a_pass_says_what_the_map_must_hold() -> None:
    """A pass reaches its result even on a map written behind the focuser's
    back; the one-event writes used by tests and tools refuse instead."""
    fm = FocusedMap()
    fm._apply(["nothing"], [_item(1)], [])  # delete of an absent id, update of a new one
    fm._apply([], [], [_item(1, x=1.0)])  # insert of a present one
    assert [(c.kind, c.obj.id) for c in fm.changes_since(0)] == [("insert", "i1"),
                                                                 ("update", "i1")]
    assert fm.get("i1") == _item(1, x=1.0)
    fm._apply([], [], [])
    assert fm.version == 2
    with pytest.raises(DuplicateObjectError):
        fm._insert(_item(1))
    with pytest.raises(ObjectNotFoundError):
        fm._update(_item(2))
    with pytest.raises(ObjectNotFoundError):
        fm._delete("i2")
    assert fm.version == 2 and _ids(fm) == {"i1"}


def test_an_object_that_changes_type_changes_bucket() -> None:
    fm = FocusedMap()
    fm._apply([], [], [_item(1), _item(2)])
    fm._apply([], [WorldObject("i1", "robot", Point(0.0, 0.0))], [])
    assert [o.id for o in fm.of_type("item")] == ["i2"]
    assert [o.id for o in fm.of_type("robot")] == ["i1"]
    assert fm.type_version("item") == fm.type_version("robot") == 3


def test_listener_failures_are_bounded() -> None:
    fm = FocusedMap()

    def broken(event: FocusEvent) -> None:
        raise RuntimeError("always")

    fm.subscribe(broken)
    logging.getLogger("mapfocus.model.focusedmap").disabled = True
    try:
        fm._apply([], [], [_item(k) for k in range(150)])
    finally:
        logging.getLogger("mapfocus.model.focusedmap").disabled = False
    assert len(fm) == 150
    failures = fm.listener_failures
    assert len(failures) == 100 and failures[-1].event.obj.id == "i149"


class Moody:
    """A user metric that raises while ``broken`` is set (everything is local)."""

    def __init__(self) -> None:
        self.broken = False

    def __call__(self, obj: WorldObject, state: RobotState, ctx: object) -> bool:
        if self.broken:
            raise ZeroDivisionError("user metric")
        return True


@pytest.mark.parametrize("cls", FOCUSERS)
@pytest.mark.parametrize("how", ["refocus", "step"])
def test_the_pass_after_a_failed_one_repairs(cls: type[MapFocuser], how: str) -> None:
    moody = Moody()
    cfg = FocusConfig({"item": Radius(2.0), "robot": FunctionMetric(moody, None, {})})
    wm = _model(3)
    wm.apply([Upsert(WorldObject("r2", "robot", Point(1.0, 1.0)))])
    focuser = cls(wm.view, cfg, STATE)
    focuser.refocus()
    wm.apply([Upsert(_item(k)) for k in range(3, 8)])  # five items enter
    moody.broken = True
    with pytest.raises(ZeroDivisionError):  # the item table was done, the robot table raised
        focuser.refocus()
    assert len(focuser.focused_map) == 4  # nothing of the failed pass was published
    moody.broken = False
    if how == "step":
        focuser.step(1.0)
    else:
        focuser.refocus()
    assert _ids(focuser.focused_map) == {f"i{k}" for k in range(8)} | {"r2"}
    assert not focuser._suspect
