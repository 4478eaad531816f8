"""ThreadedRuntime: real threads, so a blocked camera cannot stall the laser.

No test asserts a wall-clock duration: each waits (with a generous timeout)
for something to become true, so a loaded machine only makes it slower.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any

import pytest

from mapfocus.model.modeler import Op, Upsert, WorldModeler
from mapfocus.model.worldmodel import Snapshot
from mapfocus.model.worldobject import WorldObject
from mapfocus.runtime import RuntimeFaultError, ThreadedRuntime

TIMEOUT = 5.0


def wait_for(condition: Callable[[], bool], what: str) -> None:
    deadline = time.monotonic() + TIMEOUT
    while not condition():
        if time.monotonic() > deadline:
            pytest.fail(f"timed out waiting for {what}")
        time.sleep(0.002)


@dataclass
class RangeSensor:
    """Fast and cheap: a new object per reading."""

    name: str = "range"
    period: float = 0.005
    latency: float = 0.001
    reads: int = 0

    def read(self, t: float) -> Any:
        self.reads += 1
        return self.reads

    def interpret(self, reading: Any, world: Snapshot, t: float) -> Iterable[Op]:
        return [Upsert(WorldObject(f"range-{reading}", "obstacle", timestamp=t))]


@dataclass
class GatedCamera:
    """A camera whose interpretation lasts until the test opens ``gate``."""

    name: str = "camera"
    period: float = 0.01
    latency: float = 0.2
    gate: threading.Event = field(default_factory=threading.Event)
    interpreting: threading.Event = field(default_factory=threading.Event)
    read_times: list[float] = field(default_factory=list)

    def read(self, t: float) -> Any:
        self.read_times.append(t)
        return t

    def interpret(self, reading: Any, world: Snapshot, t: float) -> Iterable[Op]:
        self.interpreting.set()
        self.gate.wait(TIMEOUT)
        return [Upsert(WorldObject(self.name, "item", timestamp=reading))]


def range_count(wm: WorldModeler) -> int:
    return sum(1 for oid in wm.view.snapshot() if oid.startswith("range-"))


@pytest.fixture
def camera() -> Iterator[GatedCamera]:
    cam = GatedCamera()
    yield cam
    cam.gate.set()  # never leave a thread blocked, even when a test fails


def test_range_readings_arrive_while_the_camera_is_blocked(camera: GatedCamera) -> None:
    wm = WorldModeler()
    rt = ThreadedRuntime(wm, [RangeSensor(), camera])
    rt.start()
    try:
        assert camera.interpreting.wait(TIMEOUT)
        before = range_count(wm)
        wait_for(lambda: range_count(wm) >= before + 5, "range objects during the camera's wait")
        assert "camera" not in wm.view
        camera.gate.set()
        wait_for(lambda: "camera" in wm.view, "the camera's object")
    finally:
        camera.gate.set()
        rt.stop()
    assert not any(t.is_alive() for t in threading.enumerate() if t.name.startswith("mapfocus-"))


def test_an_overrunning_sensor_skips_missed_boundaries(camera: GatedCamera) -> None:
    wm = WorldModeler()
    with ThreadedRuntime(wm, [camera]):
        assert camera.interpreting.wait(TIMEOUT)
        time.sleep(10 * camera.period)  # let boundaries pass while it is blocked
        camera.gate.set()
        wait_for(lambda: len(camera.read_times) >= 4, "camera readings after the release")
    slots = [math.floor(t / camera.period) for t in camera.read_times]
    # A catch-up burst would read several times within one period.
    assert slots == sorted(set(slots))
    assert slots[1] - slots[0] >= 10


@dataclass
class Recorder:
    """A periodic entity that records the times it was stepped."""

    name: str = "focuser"
    period: float = 0.005
    times: list[float] = field(default_factory=list)

    def step(self, t: float) -> None:
        self.times.append(t)


def test_entities_step_in_named_daemon_threads() -> None:
    focuser = Recorder()
    with ThreadedRuntime(WorldModeler(), [RangeSensor()], [focuser]) as rt:
        wait_for(lambda: len(focuser.times) >= 3, "three focuser steps")
        threads = {t.name: t for t in threading.enumerate()}
        running_inside = rt.running
    assert running_inside and not rt.running
    assert threads["mapfocus-sensor-range"].daemon
    assert threads["mapfocus-entity-focuser"].daemon
    assert focuser.times == sorted(focuser.times)
    assert all(not t.is_alive() for t in threading.enumerate() if t.name.startswith("mapfocus-"))


class Broken(RangeSensor):
    def interpret(self, reading: Any, world: Snapshot, t: float) -> Iterable[Op]:
        raise ValueError("cannot parse frame")


def test_an_exception_in_interpret_is_reraised_from_stop() -> None:
    wm = WorldModeler()
    rt = ThreadedRuntime(wm, [Broken(name="camera"), RangeSensor()])
    rt.start()
    wait_for(lambda: bool(rt.errors), "the fault to be recorded")
    before = range_count(wm)
    wait_for(lambda: range_count(wm) > before, "the range sensor to carry on")
    with pytest.raises(RuntimeFaultError, match="cannot parse frame") as info:
        rt.stop()
    assert info.value.where == "mapfocus-sensor-camera"
    assert isinstance(info.value.original, ValueError)
    assert info.value.__cause__ is info.value.original
    rt.stop()  # already reported: a second stop is quiet


def test_a_runtime_runs_once() -> None:
    rt = ThreadedRuntime(WorldModeler(), [])
    with rt, pytest.raises(RuntimeFaultError):
        rt.start()
    with pytest.raises(RuntimeFaultError):
        rt.add_sensor(RangeSensor())


class BrokenEntity(Recorder):
    def step(self, t: float) -> None:
        raise KeyError("no such behaviour")


def test_an_exception_in_an_entity_is_reraised_from_stop() -> None:
    rt = ThreadedRuntime(WorldModeler(), [], [BrokenEntity(name="selector")])
    rt.start()
    wait_for(lambda: bool(rt.errors), "the fault to be recorded")
    with pytest.raises(RuntimeFaultError) as info:
        rt.stop()
    assert info.value.where == "mapfocus-entity-selector"


def test_a_thread_that_will_not_stop_is_reported(camera: GatedCamera) -> None:
    rt = ThreadedRuntime(WorldModeler(), [camera])
    rt.start()
    assert camera.interpreting.wait(TIMEOUT)
    with pytest.raises(RuntimeFaultError, match="mapfocus-sensor-camera"):
        rt.stop(timeout=0.01)
    camera.gate.set()
    rt.stop()  # the thread now ends; the fault was already reported
    assert not any(t.name == "mapfocus-sensor-camera" for t in threading.enumerate())


def test_a_sensor_added_while_running_starts_at_once() -> None:
    wm = WorldModeler()
    with ThreadedRuntime(wm, []) as rt:
        rt.add_sensor(RangeSensor())
        wait_for(lambda: range_count(wm) >= 2, "the late sensor's objects")


def test_stop_before_start_is_harmless() -> None:
    rt = ThreadedRuntime(WorldModeler(), [RangeSensor()])
    rt.stop()
    assert not rt.running and rt.errors == ()
