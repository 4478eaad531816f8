"""Both runtimes drive the same sensor processors and the same Map Focuser,
and give the same focused maps for the same sensor inputs (the threaded
runtime up to timing: compared once every reading is in)."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterable
from typing import Any

import numpy as np

from mapfocus.focus.config import FocusConfig
from mapfocus.focus.focuser import MapFocuser
from mapfocus.focus.metrics import All, EverywhereMetric, FieldOfView, Radius, Ttl
from mapfocus.model.modeler import Delete, Op, Upsert, WorldModeler
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import EVERYWHERE, Point
from mapfocus.model.worldmodel import Snapshot
from mapfocus.model.worldobject import WorldObject
from mapfocus.runtime.simulated import SimulatedRuntime
from mapfocus.runtime.threaded import ThreadedRuntime
from mapfocus.testing import brute_force_focus

CONFIG = FocusConfig({
    "item": Radius(2.0, dims=2),
    "robot": FieldOfView(180.0, 3.0),
    "communication": All([EverywhereMetric(), Ttl(1e9)]),
})
STATE = RobotState("r1", Point(5.0, 5.0), heading=0.3)


class Scripted:
    """Plays a fixed list of readings, one per acquisition, then goes quiet."""

    def __init__(self, name: str, period: float, latency: float,
                 readings: list[list[tuple[str, Any]]], *, sleep: float = 0.0) -> None:
        self.name, self.period, self.latency = name, period, latency
        self.readings, self.sleep = readings, sleep
        self.next = 0
        self.done = threading.Event()

    def read(self, t: float) -> list[tuple[str, Any]] | None:
        if self.next >= len(self.readings):
            self.done.set()
            return None
        self.next += 1
        return self.readings[self.next - 1]

    def interpret(self, reading: list[tuple[str, Any]], world: Snapshot,
                  t: float) -> Iterable[Op]:
        if self.sleep:
            time.sleep(self.sleep)  # real interpretation time, in the threaded runtime
        return [Delete(arg, missing_ok=True) if op == "delete" else Upsert(arg)
                for op, arg in reading]


def _script(seed: int) -> dict[str, list[list[tuple[str, Any]]]]:
    rng = np.random.default_rng(seed)
    camera, ranges, radio = [], [], []
    for k in range(30):
        camera.append([("put", WorldObject(f"i{j}", "item",
                                           Point(*rng.uniform(2, 8, 2).tolist()), timestamp=k))
                       for j in rng.choice(20, 4, replace=False).tolist()])
        if k % 7 == 3:
            camera[-1].append(("delete", f"i{int(rng.integers(20))}"))
        ranges.append([("put", WorldObject(f"r{j}", "robot",
                                           Point(*rng.uniform(3, 7, 2).tolist()), timestamp=k))
                       for j in range(2, 5)])
        radio.append([("put", WorldObject(f"m{k}", "communication", EVERYWHERE, timestamp=k))])
    return {"camera": camera, "range": ranges, "radio": radio}


def _sensors(seed: int, *, threaded: bool) -> list[Scripted]:
    s = _script(seed)
    return [
        Scripted("camera", 0.02, 0.015, s["camera"], sleep=0.015 if threaded else 0.0),
        Scripted("range", 0.004, 0.0005, s["range"]),
        Scripted("radio", 0.01, 0.0, s["radio"]),
    ]


def _simulated(seed: int) -> tuple[WorldModeler, MapFocuser, list[bool]]:
    wm = WorldModeler()
    focuser = MapFocuser(wm.view, CONFIG, STATE, period=0.005)
    checks: list[bool] = []

    class Checker:  # after each focuser step, the map is exactly the local set
        name, period = "checker", 0.005

        def step(self, t: float) -> None:
            expected = brute_force_focus(wm.view.snapshot(), CONFIG, STATE.advanced(t))
            checks.append(focuser.focused_map.ids() == expected)

    rt = SimulatedRuntime(wm, _sensors(seed, threaded=False), [focuser, Checker()])
    rt.run_until(1.0)
    return wm, focuser, checks


def test_simulated_runtime_keeps_the_focused_map_exact() -> None:
    wm, focuser, checks = _simulated(3)
    assert len(checks) == 200 and all(checks)
    assert len(wm.view) > 20 and 0 < len(focuser.focused_map) < len(wm.view)


def test_both_runtimes_give_the_same_focused_map() -> None:
    wm_sim, focuser_sim, _ = _simulated(5)
    focuser_sim.refocus(STATE)

    wm = WorldModeler()
    focuser = MapFocuser(wm.view, CONFIG, STATE, period=0.005)
    sensors = _sensors(5, threaded=True)
    with ThreadedRuntime(wm, sensors, [focuser]):
        for s in sensors:
            assert s.done.wait(timeout=30.0), f"{s.name} did not finish its script"
        # the last readings may still be interpreting: let them land
        deadline = time.monotonic() + 10.0
        while wm.view.version < wm_sim.view.version and time.monotonic() < deadline:
            time.sleep(0.01)
    focuser.refocus(STATE)
    assert wm.view.snapshot() == wm_sim.view.snapshot()
    assert focuser.focused_map.snapshot() == focuser_sim.focused_map.snapshot()
