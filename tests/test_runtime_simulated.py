"""SimulatedRuntime: sensors run in parallel at their own rates, deterministically.

Assertions are about the ORDER of events in the trace, which is what the
paper's section 3.1 demands: a slow camera must not postpone the laser.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mapfocus.model.modeler import Op, SensorProcessor, Upsert, WorldModeler
from mapfocus.model.worldmodel import Snapshot
from mapfocus.model.worldobject import WorldObject
from mapfocus.runtime import Event, PeriodicEntity, ScheduleError, SimulatedRuntime

NS = 1_000_000_000


@dataclass
class RangeSensor:
    """Writes a new object per reading: ``range-0``, ``range-1``, ..."""

    name: str = "range"
    period: float = 0.01
    latency: float = 0.001
    phase: float = 0.0
    reads: int = 0

    def read(self, t: float) -> Any:
        self.reads += 1
        return self.reads - 1

    def interpret(self, reading: Any, world: Snapshot, t: float) -> Iterable[Op]:
        return [Upsert(WorldObject(f"{self.name}-{reading}", "obstacle", timestamp=t))]


@dataclass
class Camera:
    """Updates one object with the time of its frame; remembers what it saw."""

    name: str = "camera"
    period: float = 0.1
    latency: float = 0.2
    seen_versions: list[int] = field(default_factory=list)

    def read(self, t: float) -> Any:
        return t

    def interpret(self, reading: Any, world: Snapshot, t: float) -> Iterable[Op]:
        self.seen_versions.append(world.version)
        return [Upsert(WorldObject(self.name, "item", timestamp=reading))]


@dataclass
class Focuser:
    """A periodic entity that notes, at each step, whether the camera's object is there."""

    modeler: WorldModeler
    name: str = "focuser"
    period: float = 0.1
    saw_camera: list[tuple[float, bool]] = field(default_factory=list)

    def step(self, t: float) -> None:
        self.saw_camera.append((round(t, 9), "camera" in self.modeler.view))


def make_runtime(*, entities: bool = False) -> tuple[SimulatedRuntime, WorldModeler]:
    wm = WorldModeler()
    ents: list[PeriodicEntity] = [Focuser(wm)] if entities else []
    return SimulatedRuntime(wm, [RangeSensor(), Camera()], ents), wm


def index_of(trace: list[Event], kind: str, name: str, time: float) -> int:
    return next(
        i
        for i, e in enumerate(trace)
        if e.kind == kind and e.name == name and e.time == pytest.approx(time)
    )


def ns(seconds: float) -> int:
    return round(seconds * NS)


# -- the range sensor is not held back by the camera ---------------------------
def test_range_keeps_applying_while_camera_interprets() -> None:
    rt, _ = make_runtime()
    rt.run_until(0.25)
    trace = rt.trace
    start = index_of(trace, "acquire", "camera", 0.0)
    end = index_of(trace, "apply", "camera", 0.2)
    during = [e for e in trace[start:end] if e.kind == "apply" and e.name == "range"]
    assert len(during) == 20
    assert [ns(e.time) for e in during] == [ns(0.001) + k * ns(0.01) for k in range(20)]


def test_camera_drops_acquisitions_while_busy() -> None:
    rt, _ = make_runtime()
    rt.run_until(0.65)
    assert [e.time for e in rt.events("drop", "camera")] == pytest.approx([0.1, 0.3, 0.5])
    assert [e.time for e in rt.events("acquire", "camera")] == pytest.approx([0.0, 0.2, 0.4, 0.6])
    assert all(e.detail.startswith("busy until") for e in rt.events("drop"))
    assert rt.events("drop", "range") == []


def test_apply_at_t_precedes_acquisition_at_t() -> None:
    rt, _ = make_runtime()
    rt.run_until(0.25)
    assert index_of(rt.trace, "apply", "camera", 0.2) < index_of(rt.trace, "acquire", "camera", 0.2)


def test_interpret_sees_the_world_at_acquisition_time() -> None:
    wm = WorldModeler()
    camera = Camera()
    rt = SimulatedRuntime(wm, [RangeSensor(), camera])
    rt.run_until(0.25)
    range_applies_before_02 = len([e for e in rt.events("apply", "range") if e.time < 0.2])
    # At 0.0 the world was empty; at 0.2 it had the range objects and the camera's first frame.
    assert camera.seen_versions == [0, range_applies_before_02 + 1]
    assert wm.view.get("camera") is not None
    assert wm.view.get("camera").timestamp == pytest.approx(0.0)  # type: ignore[union-attr]


def test_applies_at_t_precede_entity_steps_at_t() -> None:
    wm = WorldModeler()
    focuser = Focuser(wm)
    rt = SimulatedRuntime(wm, [RangeSensor(), Camera()], [focuser])
    rt.run_until(0.45)
    assert index_of(rt.trace, "apply", "camera", 0.2) < index_of(rt.trace, "step", "focuser", 0.2)
    # The camera's frame of 0.0 becomes visible to the focuser exactly at 0.2.
    assert focuser.saw_camera == [(0.0, False), (0.1, False), (0.2, True), (0.3, True), (0.4, True)]


# -- determinism and exact timing ---------------------------------------------
def test_same_inputs_same_trace() -> None:
    first, wm1 = make_runtime(entities=True)
    second, wm2 = make_runtime(entities=True)
    first.run_until(2.0)
    second.run_until(2.0)
    assert first.trace == second.trace
    assert len(first.trace) > 200
    assert wm1.view.snapshot().serial() == wm2.view.snapshot().serial()


def test_integer_ns_timing_gives_exactly_100_acquisitions_per_second() -> None:
    rt = SimulatedRuntime(WorldModeler(), [RangeSensor()])
    rt.run_for(1.0)
    times = [e.time for e in rt.events("acquire", "range")]
    assert len(times) == 100
    assert times == [k / 100 for k in range(100)]  # no accumulated rounding error


def test_no_drift_over_a_long_run() -> None:
    sensor = RangeSensor(latency=0.0)
    rt = SimulatedRuntime(WorldModeler(), [sensor], record=False)
    rt.run_for(100.0)
    assert sensor.reads == 10_000
    assert rt.now == 100.0


def test_split_runs_equal_one_run() -> None:
    whole, _ = make_runtime(entities=True)
    whole.run_until(1.0)
    parts, _ = make_runtime(entities=True)
    for _ in range(10):
        parts.run_for(0.1)
    assert parts.trace == whole.trace
    assert parts.now == whole.now == 1.0


def test_run_until_excludes_events_due_at_the_end() -> None:
    rt = SimulatedRuntime(WorldModeler(), [RangeSensor()])
    rt.run_until(0.01)
    assert [e.kind for e in rt.trace] == ["acquire", "apply"]
    rt.run_until(0.01)  # running to now does nothing
    assert len(rt.trace) == 2


# -- options ------------------------------------------------------------------
def test_phase_and_start_offset_the_schedule() -> None:
    rt = SimulatedRuntime(WorldModeler(), [RangeSensor(phase=0.005)], start=10.0)
    rt.run_for(0.03)
    times = [ns(e.time) for e in rt.events("acquire")]
    assert times == [ns(10.005), ns(10.015), ns(10.025)]


def test_a_none_reading_is_not_interpreted_and_leaves_the_sensor_free() -> None:
    class Silent(RangeSensor):
        def read(self, t: float) -> Any:
            return None

    wm = WorldModeler()
    rt = SimulatedRuntime(wm, [Silent(latency=0.05)])
    rt.run_for(0.1)
    assert [e.detail for e in rt.trace] == ["no reading"] * 10
    assert wm.view.version == 0


def test_sensor_added_later_starts_at_now() -> None:
    rt = SimulatedRuntime(WorldModeler(), [])
    rt.run_for(0.5)
    rt.add_sensor(RangeSensor())
    rt.run_for(0.02)
    assert [ns(e.time) for e in rt.events("acquire")] == [ns(0.5), ns(0.51)]


def test_without_recording_the_world_still_changes() -> None:
    wm = WorldModeler()
    rt = SimulatedRuntime(wm, [RangeSensor()], record=False)
    rt.run_for(0.1)
    assert rt.trace == []
    assert len(wm.view) == 10


@pytest.mark.parametrize(
    "sensor",
    [
        RangeSensor(period=0.0),
        RangeSensor(period=-1.0),
        RangeSensor(period=float("nan")),
        RangeSensor(period=1e-12),  # rounds to 0 ns
        RangeSensor(latency=-0.1),
        RangeSensor(phase=float("inf")),
    ],
)
def test_unschedulable_timings_are_refused(sensor: RangeSensor) -> None:
    with pytest.raises(ScheduleError):
        SimulatedRuntime(WorldModeler(), [sensor])


def test_cannot_run_backwards() -> None:
    rt = SimulatedRuntime(WorldModeler(), [], start=1.0)
    with pytest.raises(ScheduleError):
        rt.run_until(0.5)


def test_processors_satisfy_the_protocols() -> None:
    wm = WorldModeler()
    assert isinstance(RangeSensor(), SensorProcessor)
    assert isinstance(Focuser(wm), PeriodicEntity)


# -- property: latency is honoured and a busy sensor never re-enters ----------
@dataclass
class Flaky(RangeSensor):
    """Sometimes has nothing to report, to exercise empty acquisitions too."""

    silent_every: int = 0

    def read(self, t: float) -> Any:
        n = super().read(t)
        return None if self.silent_every and n % self.silent_every == 0 else n


sensor_specs = st.lists(
    st.tuples(
        st.integers(1, 50).map(lambda ms: ms / 1000),  # period
        st.integers(0, 120).map(lambda ms: ms / 1000),  # latency
        st.integers(0, 30).map(lambda ms: ms / 1000),  # phase
        st.integers(0, 4),  # silent every n-th reading (0: never)
    ),
    min_size=1,
    max_size=5,
)


@settings(database=None, deadline=None, max_examples=60)
@given(sensor_specs)
def test_applies_follow_acquires_by_exactly_the_latency(
    specs: list[tuple[float, float, float, int]],
) -> None:
    sensors = [
        Flaky(name=f"s{i}", period=p, latency=lat, phase=ph, silent_every=n)
        for i, (p, lat, ph, n) in enumerate(specs)
    ]
    rt = SimulatedRuntime(WorldModeler(), sensors)
    rt.run_for(0.5)
    for sensor in sensors:
        check_sensor_trace(rt.trace, sensor, end=0.5)


def check_sensor_trace(trace: list[Event], sensor: Flaky, *, end: float) -> None:
    """Walk one sensor's events in trace order, tracking when it is busy."""
    latency_ns = ns(sensor.latency)
    busy_until: int | None = None
    schedule = 0  # acquisitions (taken or dropped) so far
    for event in (e for e in trace if e.name == sensor.name):
        t = ns(event.time)
        if event.kind == "apply":
            assert busy_until == t  # exactly latency after its acquire
            busy_until = None
            continue
        assert t == ns(sensor.phase) + schedule * ns(sensor.period)
        schedule += 1
        if event.kind == "drop":
            assert busy_until is not None and t < busy_until
        else:
            assert busy_until is None  # never acquires during its own busy interval
            if event.detail != "no reading":
                busy_until = t + latency_ns
    due_before_end = -(-(ns(end) - ns(sensor.phase)) // ns(sensor.period))
    assert schedule == due_before_end
