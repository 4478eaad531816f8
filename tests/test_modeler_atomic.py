"""Atomic operations for sensors that run at the same time: compare-and-set and retry.

Two trackers that read a counter from their snapshot and write it back plus
one lose increments with a plain upsert (one overwrites the other's); with
:class:`CompareAndSet` the overtaken one is refused and interprets its
reading again, so none is lost. Two sensors creating the same new object do
not fail either: the second one finds the first one's object and merges.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from typing import Any

import pytest

from mapfocus.errors import UnknownTypeError, WriteConflictError
from mapfocus.model.modeler import CompareAndSet, Delete, Op, Upsert, WorldModeler
from mapfocus.model.objecttypes import AttributeSpec, ObjectType, TypeRegistry
from mapfocus.model.worldmodel import Snapshot
from mapfocus.model.worldobject import WorldObject
from mapfocus.runtime import ThreadedRuntime

RUN_S = 0.6


def _counter(n: int) -> WorldObject:
    return WorldObject("n", "counter", attributes={"n": n})


@pytest.fixture
def busy_gil() -> Iterator[None]:
    """Switch threads every 20 us (default 5 ms): interleavings come quickly."""
    before = sys.getswitchinterval()
    sys.setswitchinterval(2e-5)
    yield
    sys.setswitchinterval(before)


@dataclass
class Incrementer:
    """A read-modify-write sensor: the counter it read, plus one."""

    name: str
    period: float = 0.0002
    latency: float = 0.0
    reads: int = 0
    tries: int = 0

    def read(self, t: float) -> Any:
        self.reads += 1
        return self.reads

    def interpret(self, reading: Any, world: Snapshot, t: float) -> Iterable[Op]:
        self.tries += 1
        old = world.get("n")
        n = 0 if old is None else old.attributes["n"]
        time.sleep(0)  # give the other one its chance to overtake
        return [CompareAndSet(_counter(n + 1), old)]


def test_two_read_modify_write_sensors_lose_no_increment(busy_gil: None) -> None:
    wm = WorldModeler()
    a, b = Incrementer("a"), Incrementer("b")
    with ThreadedRuntime(wm, [a, b]) as rt:
        time.sleep(RUN_S)
    assert rt.errors == ()
    got = wm.view.get("n")
    assert got is not None
    assert got.attributes["n"] == a.reads + b.reads  # every increment is there
    assert a.reads > 50 and b.reads > 50
    # Not vacuous: the two did overtake each other, and were retried.
    assert a.tries + b.tries > a.reads + b.reads


@dataclass
class Tracker:
    """Sees the same new object as another sensor: merges its name into it."""

    name: str
    period: float = 0.0005
    latency: float = 0.0
    reads: int = 0

    def read(self, t: float) -> Any:
        self.reads += 1
        return self.reads

    def interpret(self, reading: Any, world: Snapshot, t: float) -> Iterable[Op]:
        old = world.get("track-1")
        seen = () if old is None else old.attributes["seen_by"]
        if self.name in seen:
            return []
        merged = WorldObject("track-1", "item", attributes={"seen_by": tuple(sorted(
            {*seen, self.name}))})
        return [CompareAndSet(merged, old)]  # old None: create it only if still absent


def test_two_sensors_creating_the_same_id_both_succeed(busy_gil: None) -> None:
    for _ in range(20):  # 20 races, each from an empty model
        wm = WorldModeler()
        sensors = [Tracker("cam"), Tracker("lidar")]
        with ThreadedRuntime(wm, sensors) as rt:
            deadline = time.monotonic() + 5.0
            while ((got := wm.view.get("track-1")) is None
                   or len(got.attributes["seen_by"]) < 2) and time.monotonic() < deadline:
                time.sleep(0.0005)
        assert rt.errors == ()
        assert all(t.is_alive() is False for t in threading.enumerate()
                   if t.name.startswith("mapfocus-sensor-"))
        final = wm.view.get("track-1")
        assert final is not None and final.attributes["seen_by"] == ("cam", "lidar")


def test_a_conflict_refuses_the_whole_batch() -> None:
    wm = WorldModeler()
    wm.apply([Upsert(_counter(1))])
    stale = wm.view.get("n")
    wm.apply([Upsert(_counter(2))])
    version = wm.view.version
    with pytest.raises(WriteConflictError, match="'n' changed since it was read"):
        wm.apply([Upsert(WorldObject("other", "item")), CompareAndSet(_counter(3), stale)])
    assert wm.view.version == version and "other" not in wm.view  # nothing written
    with pytest.raises(WriteConflictError):  # expected absent, but it is there
        wm.apply([CompareAndSet(_counter(3), None)])


def test_compare_and_set_sees_the_batchs_earlier_writes() -> None:
    wm = WorldModeler()
    wm.apply([Upsert(_counter(1))])
    first = _counter(5)
    wm.apply([Delete("n"), CompareAndSet(first, None), CompareAndSet(_counter(6), first)])
    got = wm.view.get("n")
    assert got is not None and got.attributes["n"] == 6
    assert [c.kind for c in wm.view.changes_since(1)] == ["delete", "insert", "update"]


def test_compare_and_set_is_checked_against_the_declared_types() -> None:
    types = TypeRegistry({"counter": ObjectType("counter", {"n": AttributeSpec("n", "int")})})
    wm = WorldModeler(types=types)
    with pytest.raises(UnknownTypeError):
        wm.apply([CompareAndSet(WorldObject("x", "gizmo"), None)])


class Overtaken:
    """A sensor whose interpretation is overtaken ``times`` times by another write."""

    name, period, latency = "tracker", 0.01, 0.0

    def __init__(self, wm: WorldModeler, times: int) -> None:
        self.wm, self.times, self.calls = wm, times, 0

    def read(self, t: float) -> Any:
        return 1

    def interpret(self, reading: Any, world: Snapshot, t: float) -> Iterable[Op]:
        self.calls += 1
        old = world.get("n")
        n = 0 if old is None else old.attributes["n"]
        if self.calls <= self.times:  # someone else writes while we think
            self.wm.apply([Upsert(_counter(n + 100))])
        return [CompareAndSet(_counter(n + 1), old)]


def test_process_interprets_again_after_a_conflict() -> None:
    wm = WorldModeler()
    sensor = Overtaken(wm, times=2)
    wm.process(sensor, 1, 0.0)
    got = wm.view.get("n")
    assert sensor.calls == 3 and got is not None and got.attributes["n"] == 201


def test_process_gives_up_after_its_retries() -> None:
    wm = WorldModeler()
    sensor = Overtaken(wm, times=10)
    with pytest.raises(WriteConflictError):
        wm.process(sensor, 1, 0.0, retries=3)
    assert sensor.calls == 4
