"""The World Modeler is the only writer; readers get snapshots they cannot change."""

from __future__ import annotations

import dataclasses

import pytest

from mapfocus.errors import (
    DuplicateObjectError,
    HistoryTruncatedError,
    ObjectNotFoundError,
    ReadOnlyError,
    UnknownTypeError,
)
from mapfocus.focus.config import FocusConfig
from mapfocus.focus.focuser import MapFocuser
from mapfocus.focus.metrics import Radius
from mapfocus.lang.rules import builtin_types
from mapfocus.model.modeler import Delete, Insert, Update, Upsert, WorldModeler
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import EVERYWHERE, Point
from mapfocus.model.worldobject import WorldObject
from mapfocus.testing import brute_force_focus


def _item(i: int, x: float = 0.0) -> WorldObject:
    return WorldObject(f"i{i}", "item", Point(x, 0.0), timestamp=1.0, source="sensor:camera")


def test_readers_cannot_modify_snapshots_views_or_objects() -> None:
    wm = WorldModeler()
    wm.apply([Insert(_item(1))])
    snap, view = wm.view.snapshot(), wm.view
    for attempt in (
        lambda: snap.__setitem__("i2", _item(2)),
        lambda: snap.__delitem__("i1"),
        lambda: snap.insert(_item(2)),
        lambda: snap.clear(),
        lambda: setattr(snap, "version", 99),
        lambda: view.__setitem__("i2", _item(2)),
        lambda: view.delete("i1"),
        lambda: setattr(view, "_model", None),
    ):
        with pytest.raises(ReadOnlyError):
            attempt()
    with pytest.raises(TypeError):
        snap._objects["i2"] = _item(2)  # type: ignore[index]  # the storage is a proxy
    with pytest.raises(dataclasses.FrozenInstanceError):
        snap["i1"].location = Point(5, 5)  # type: ignore[misc]
    with pytest.raises(TypeError):
        snap["i1"].attributes["x"] = 1  # type: ignore[index]
    assert len(wm.view) == 1 and wm.view.get("i1") == _item(1)


def test_snapshot_is_stable_while_the_writer_goes_on() -> None:
    wm = WorldModeler()
    wm.apply([Insert(_item(i, float(i))) for i in range(5)])
    snap = wm.view.snapshot()
    wm.apply([Update(_item(0, 99.0)), Delete("i1"), Insert(_item(7))])
    assert snap.version == 5 and len(snap) == 5
    assert snap["i0"].location == Point(0, 0) and "i1" in snap and "i7" not in snap
    assert [o.id for o in snap.serial()] == ["i0", "i1", "i2", "i3", "i4"]
    assert wm.view.get("i0").location == Point(99, 0)  # type: ignore[union-attr]


def test_changes_since_a_version() -> None:
    wm = WorldModeler()
    v0 = wm.apply([Insert(_item(1)), Insert(_item(2))])
    wm.apply([Update(_item(1, 3.0)), Delete("i2")])
    changes = wm.view.changes_since(v0)
    assert [(c.version, c.kind, c.obj.id) for c in changes] == [
        (3, "update", "i1"), (4, "delete", "i2")]
    assert changes[1].obj == _item(2)  # a delete carries the removed value
    assert wm.view.changes_since(wm.view.version) == ()


def test_a_refused_batch_writes_nothing() -> None:
    wm = WorldModeler(types=builtin_types().copy())
    wm.apply([Insert(_item(1))])
    bad_batches = [
        ([Insert(_item(2)), Insert(_item(1))], DuplicateObjectError),
        ([Insert(_item(2)), Update(_item(3))], ObjectNotFoundError),
        ([Insert(_item(2)), Delete("nope")], ObjectNotFoundError),
        ([Insert(_item(2)), Insert(WorldObject("x", "puck", Point(0, 0)))], UnknownTypeError),
        ([Insert(WorldObject("x", "item", Point(0, 0), {"colr": "red"}))], UnknownTypeError),
        ([Insert(WorldObject("c", "communication", Point(1, 1)))], UnknownTypeError),
        ([Insert(WorldObject("c", "item", EVERYWHERE))], UnknownTypeError),
    ]
    for batch, error in bad_batches:
        with pytest.raises(error):
            wm.apply(batch)
        assert wm.view.version == 1 and sorted(wm.view.snapshot()) == ["i1"]
    wm.apply([Delete("nope", missing_ok=True), Upsert(_item(1, 2.0)), Upsert(_item(4))])
    assert sorted(wm.view.snapshot()) == ["i1", "i4"]


def test_focuser_does_not_depend_on_the_change_log_history() -> None:
    wm = WorldModeler(history=4)
    state = RobotState("r1", Point(0, 0))
    cfg = FocusConfig({"item": Radius(1.5)})
    focuser = MapFocuser(wm.view, cfg, state)
    wm.apply([Insert(_item(i, i * 0.5)) for i in range(6)])
    focuser.refocus()
    for step in range(20):  # far more changes than the log keeps
        wm.apply([Upsert(_item(i, (i + step) % 7 * 0.5)) for i in range(6)])
        wm.apply([Delete(f"i{step % 6}")])
        wm.apply([Upsert(_item(step % 6, 0.1))])
    with pytest.raises(HistoryTruncatedError):
        wm.view.changes_since(1)
    focuser.refocus()
    assert focuser.focused_map.ids() == brute_force_focus(wm.view.snapshot(), cfg, state)
    for oid in focuser.focused_map.ids():
        assert focuser.focused_map.get(oid) == wm.view.get(oid)


def test_focused_map_events_follow_algorithm_1() -> None:
    wm = WorldModeler()
    events: list[tuple[str, str]] = []
    focuser = MapFocuser(wm.view, FocusConfig({"item": Radius(1.0)}), RobotState("r1"))
    focuser.focused_map.subscribe(lambda e: events.append((e.kind, e.obj.id)))
    wm.apply([Insert(_item(1, 0.5)), Insert(_item(2, 3.0))])
    focuser.refocus()
    assert events == [("insert", "i1")]
    focuser.refocus()  # nothing changed: no event
    assert events == [("insert", "i1")]
    wm.apply([Upsert(_item(1, 0.6)), Upsert(_item(2, 0.9))])
    focuser.refocus()
    assert events[1:] == [("update", "i1"), ("insert", "i2")]
    wm.apply([Delete("i1")])
    focuser.refocus(RobotState("r1", Point(5.0, 0.0)))
    assert events[3:] == [("delete", "i1"), ("delete", "i2")]
    assert len(focuser.focused_map) == 0
    assert [c.kind for c in focuser.focused_map.changes_since(0)] == [
        "insert", "update", "insert", "delete", "delete"]


def test_an_unsubscribed_listener_is_no_longer_called() -> None:
    wm = WorldModeler()
    events: list[str] = []
    focuser = MapFocuser(wm.view, FocusConfig({"item": Radius(1.0)}), RobotState("r1"))

    def listener(event: object) -> None:
        events.append("called")

    focuser.focused_map.subscribe(listener)
    wm.apply([Insert(_item(1, 0.5))])
    focuser.refocus()
    focuser.focused_map.unsubscribe(listener)
    wm.apply([Insert(_item(2, 0.5))])
    focuser.refocus()
    assert events == ["called"]
    assert focuser.focused_map.ids() == {"i1", "i2"}
