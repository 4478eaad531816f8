"""What a thread of the threaded runtime does when its work raises: the declared policy.

``"restart"`` (the default) waits out an exponential backoff with a cap and
carries on; ``"stop"`` stops the whole runtime. Either way each failure is
logged and kept in ``rt.errors``. As in tests/test_runtime_threaded.py, no
test asserts an upper bound on a wall-clock duration: each waits (with a
generous timeout) for something to become true.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import pytest

from mapfocus.errors import DuplicateObjectError
from mapfocus.model.modeler import Insert, Op, Upsert, WorldModeler
from mapfocus.model.worldmodel import Snapshot
from mapfocus.model.worldobject import WorldObject
from mapfocus.runtime import RuntimeFaultError, ScheduleError, ThreadedRuntime
from mapfocus.runtime.threaded import Backoff

TIMEOUT = 5.0
LOGGER = "mapfocus.runtime.threaded"


def wait_for(condition: Callable[[], bool], what: str) -> None:
    deadline = time.monotonic() + TIMEOUT
    while not condition():
        if time.monotonic() > deadline:
            pytest.fail(f"timed out waiting for {what}")
        time.sleep(0.002)


@dataclass
class Flaky:
    """Raises at its first ``fails`` readings (``fails=-1``: at every one), then
    writes an object per reading; records when it was read."""

    name: str = "camera"
    fails: int = 3
    period: float = 0.001
    latency: float = 0.0
    on_error: str | None = None
    times: list[float] = field(default_factory=list)

    def read(self, t: float) -> Any:
        self.times.append(time.monotonic())
        if self.fails < 0 or len(self.times) <= self.fails:
            raise OSError(f"grabber timed out ({len(self.times)})")
        return len(self.times)

    def interpret(self, reading: Any, world: Snapshot, t: float) -> Iterable[Op]:
        return [Upsert(WorldObject(self.name, "item", attributes={"n": reading}))]


@dataclass
class Steady:
    name: str = "range"
    period: float = 0.002
    latency: float = 0.0
    reads: int = 0

    def read(self, t: float) -> Any:
        self.reads += 1
        return self.reads

    def interpret(self, reading: Any, world: Snapshot, t: float) -> Iterable[Op]:
        return [Upsert(WorldObject(self.name, "obstacle", attributes={"n": reading}))]


def test_restart_waits_an_exponential_backoff_then_carries_on(
        caplog: pytest.LogCaptureFixture) -> None:
    camera = Flaky(fails=4)
    wm = WorldModeler()
    rt = ThreadedRuntime(wm, [camera], backoff=Backoff(initial=0.01, factor=2.0, cap=0.03))
    with caplog.at_level(logging.WARNING, logger=LOGGER):
        rt.start()
        wait_for(lambda: "camera" in wm.view, "the camera to recover")
        with pytest.raises(RuntimeFaultError, match=r"grabber timed out \(1\)") as info:
            rt.stop()
    assert info.value.where == "mapfocus-sensor-camera"
    assert [str(e.original) for e in rt.errors] == [f"grabber timed out ({k})"
                                                    for k in (1, 2, 3, 4)]
    assert rt.failure_count == 4 and rt.stopped_by is None
    gaps = [b - a for a, b in zip(camera.times, camera.times[1:], strict=False)][:4]
    for gap, backoff in zip(gaps, (0.01, 0.02, 0.03, 0.03), strict=True):  # doubled, capped
        assert gap >= backoff * 0.95
    restarts = [r for r in caplog.records if "restarting in" in r.getMessage()]
    assert len(restarts) == 4 and restarts[0].exc_info is not None  # logged with the traceback
    assert "failure 3 in a row" in restarts[2].getMessage()


def test_a_sensor_that_always_fails_is_retried_at_the_cap_and_others_carry_on(
        caplog: pytest.LogCaptureFixture) -> None:
    camera, ranger = Flaky(fails=-1), Steady()
    wm = WorldModeler()
    with caplog.at_level(logging.ERROR, logger=LOGGER):
        rt = ThreadedRuntime(wm, [camera, ranger], backoff=Backoff(0.005, 4.0, 0.02))
        rt.start()
        wait_for(lambda: len(camera.times) >= 6, "six attempts")
        seen = ranger.reads
        wait_for(lambda: ranger.reads > seen + 5, "the range sensor to carry on")
        with pytest.raises(RuntimeFaultError):
            rt.stop()
    gaps = [b - a for a, b in zip(camera.times, camera.times[1:], strict=False)]
    assert all(g >= 0.02 * 0.95 for g in gaps[2:])  # no busy loop: at least the cap
    assert rt.failure_count == len(rt.errors) >= 6


def test_stop_policy_stops_every_thread(caplog: pytest.LogCaptureFixture) -> None:
    camera, ranger = Flaky(fails=1, on_error="stop"), Steady()  # declared by the sensor
    wm = WorldModeler()
    with caplog.at_level(logging.ERROR, logger=LOGGER):
        rt = ThreadedRuntime(wm, [ranger, camera])  # the runtime's default: restart
        rt.start()
        assert rt.wait(TIMEOUT)  # the robot stopped by itself
        assert not rt.running
        for t in threading.enumerate():
            if t.name.startswith("mapfocus-"):
                t.join(TIMEOUT)
        stopped_at = ranger.reads
        time.sleep(0.02)
        assert ranger.reads == stopped_at  # the other sensor stopped too
        assert "camera" not in wm.view
        with pytest.raises(RuntimeFaultError) as info:
            rt.stop()
    assert rt.stopped_by is info.value and info.value.where == "mapfocus-sensor-camera"
    assert len(camera.times) == 1 and rt.failure_count == 1
    assert any("stopping the runtime" in r.getMessage() for r in caplog.records)


def test_stop_policy_for_the_whole_runtime_covers_entities() -> None:
    @dataclass
    class BadEntity:
        name: str = "selector"
        period: float = 0.001

        def step(self, t: float) -> None:
            raise KeyError("no such behaviour")

    logging.getLogger(LOGGER).disabled = True
    try:
        rt = ThreadedRuntime(WorldModeler(), [Steady()], [BadEntity()], on_error="stop")
        rt.start()
        assert rt.wait(TIMEOUT)
        with pytest.raises(RuntimeFaultError) as info:
            rt.stop()
    finally:
        logging.getLogger(LOGGER).disabled = False
    assert info.value.where == "mapfocus-entity-selector"


def test_a_sensor_whose_insert_is_refused_keeps_running() -> None:
    """Two sensors inserting the same id (a mistake: they should upsert): the
    loser's failure is reported and, restarted, it keeps sensing."""

    @dataclass
    class Inserter(Steady):
        def interpret(self, reading: Any, world: Snapshot, t: float) -> Iterable[Op]:
            return [Insert(WorldObject(f"x{reading}", "item"))]

    a, b = Inserter(name="a"), Inserter(name="b")
    logging.getLogger(LOGGER).disabled = True
    try:
        rt = ThreadedRuntime(WorldModeler(), [a, b], backoff=Backoff(initial=0.001, cap=0.001))
        rt.start()
        wait_for(lambda: rt.failure_count >= 3, "refused inserts")
        before = (a.reads, b.reads)
        wait_for(lambda: a.reads > before[0] and b.reads > before[1], "both to carry on")
        with pytest.raises(RuntimeFaultError):
            rt.stop()
    finally:
        logging.getLogger(LOGGER).disabled = False
    assert all(isinstance(e.original, DuplicateObjectError) for e in rt.errors)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"on_error": "ignore"}, "on_error must be one of 'restart', 'stop', not 'ignore'"),
    ({"retries": -1}, "retries must be a whole number >= 0"),
])
def test_a_bad_policy_is_refused_by_name(kwargs: dict[str, Any], message: str) -> None:
    with pytest.raises(ScheduleError, match=message):
        ThreadedRuntime(WorldModeler(), [], **kwargs)


def test_a_bad_policy_on_a_sensor_is_refused_when_added() -> None:
    rt = ThreadedRuntime(WorldModeler(), [])
    with pytest.raises(ScheduleError, match="'camera': on_error must be one of"):
        rt.add_sensor(Flaky(on_error="retry"))


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"initial": 0.0}, "initial must be a positive number"),
    ({"cap": float("inf")}, "cap must be a positive number"),
    ({"factor": 0.5}, "factor must be a number >= 1"),
    ({"initial": 2.0, "cap": 1.0}, "cap .* is below initial"),
])
def test_a_bad_backoff_is_refused_by_name(kwargs: dict[str, Any], message: str) -> None:
    with pytest.raises(ScheduleError, match=message):
        Backoff(**kwargs)


def test_backoff_never_overflows() -> None:
    assert Backoff(initial=1.0, factor=10.0, cap=60.0).after(10_000) == 60.0
