"""A stress test of the threaded runtime: no reader ever sees a torn focused map.

Four sensor threads write the world model as fast as they can, two Map
Focusers (the reference and the fast one) refocus it every millisecond, and
four reader threads read both focused maps in every way a Selector may
(``snapshot()``, ``of_type()``, iteration, ``len``) while it all runs, and
the world model's snapshots as a control.

Each sensor writes its objects in one batch, every object of the batch
stamped with the batch's number, so in every version of the world model a
sensor's objects all carry one stamp and there are exactly ``K`` of them.
Two sensors rewrite the same ids (a pass then *updates* them: a torn read
mixes two stamps); two write a fresh set of ids each time and delete the
previous set (a pass deletes, then inserts: a torn read sees fewer than
``K``). A focused map that is one pass's result is ``IsLocal`` of one
model version, and every object here is local, so it satisfies the same
invariant; a reader that sees it broken has seen two passes at once.

The run is bounded (:data:`RUN_S` of wall time). The GIL's switch interval
is shortened for the run, so that threads interleave often enough for a
torn read to show within it if publication were not atomic (with the
per-event writes of before: hundreds per run).
"""

from __future__ import annotations

import sys
import threading
import time
from collections import Counter
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any

import pytest

from mapfocus.focus.config import FocusConfig
from mapfocus.focus.focuser import MapFocuser
from mapfocus.focus.metrics import Radius
from mapfocus.focus.small import FastMapFocuser
from mapfocus.model.focusedmap import FocusedMap
from mapfocus.model.modeler import Delete, Op, Upsert, WorldModeler
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import Point
from mapfocus.model.worldmodel import Snapshot, WorldModelView
from mapfocus.model.worldobject import WorldObject
from mapfocus.runtime import ThreadedRuntime

RUN_S = 2.0  #: wall time of the run
K = 12  #: objects per sensor batch
TYPES = ("item", "obstacle")


@dataclass
class StampingSensor:
    """Writes ``K`` objects per reading, all stamped with the reading's number.

    ``fresh`` sensors use new ids each time and delete the previous ones in
    the same batch; the others rewrite the same ids.
    """

    name: str
    type: str
    fresh: bool
    period: float = 0.0005
    latency: float = 0.0
    reads: int = 0

    def read(self, t: float) -> Any:
        self.reads += 1
        return self.reads

    def ids(self, stamp: int) -> list[str]:
        tag = f"{stamp % 2}-" if self.fresh else ""
        return [f"{self.name}-{tag}{j}" for j in range(K)]

    def interpret(self, reading: Any, world: Snapshot, t: float) -> Iterable[Op]:
        stamp = int(reading)
        ops: list[Op] = []
        if self.fresh and stamp > 1:
            ops += [Delete(oid, missing_ok=True) for oid in self.ids(stamp - 1)]
        ops += [Upsert(WorldObject(oid, self.type, Point(0.1 * j, 0.0),
                                   {"stamp": stamp, "sensor": self.name}, timestamp=t))
                for j, oid in enumerate(self.ids(stamp))]
        return ops


def torn(objs: Iterable[WorldObject]) -> bool:
    """True unless, per sensor, the objects carry one stamp and there are ``K``."""
    stamps: dict[str, set[int]] = {}
    count: Counter[str] = Counter()
    for obj in objs:
        sensor = obj.attributes["sensor"]
        stamps.setdefault(sensor, set()).add(obj.attributes["stamp"])
        count[sensor] += 1
    return any(len(s) != 1 for s in stamps.values()) or any(n != K for n in count.values())


@dataclass
class Reader:
    """A thread reading focused maps until ``stop`` is set, counting torn reads."""

    maps: list[FocusedMap]
    world: WorldModelView
    stop: threading.Event
    reads: Counter[str] = field(default_factory=Counter)
    torn: Counter[str] = field(default_factory=Counter)
    errors: list[BaseException] = field(default_factory=list)

    def run(self) -> None:
        try:
            while not self.stop.is_set():
                for fm in self.maps:
                    self.check("snapshot", lambda: fm.snapshot().values())  # noqa: B023
                    self.check("iteration", lambda: list(fm))  # noqa: B023
                    for type_name in TYPES:
                        self.check("of_type", lambda: fm.of_type(type_name))  # noqa: B023
                    n = len(fm)
                    self.reads["len"] += 1
                    self.torn["len"] += n % K != 0
                # The world model itself, as a control (its batches were always atomic).
                self.check("world model", lambda: self.world.snapshot().values())
        except BaseException as exc:  # a reader that dies must fail the test, not hide
            self.errors.append(exc)

    def check(self, kind: str, read: Any) -> None:
        self.reads[kind] += 1
        try:
            objs = list(read())
        except RuntimeError:  # "dictionary changed size during iteration": torn too
            self.torn[kind] += 1
            return
        self.torn[kind] += torn(objs)


@pytest.fixture
def busy_gil() -> Iterator[None]:
    """Switch threads every 20 us (default 5 ms) while the test runs."""
    before = sys.getswitchinterval()
    sys.setswitchinterval(2e-5)
    yield
    sys.setswitchinterval(before)


def test_readers_never_see_a_torn_focused_map(busy_gil: None) -> None:
    wm = WorldModeler()
    sensors = [StampingSensor(f"s{k}", TYPES[k % 2], fresh=k >= 2) for k in range(4)]
    cfg = FocusConfig({t: Radius(50.0) for t in TYPES})
    state = RobotState("r1", Point(0.0, 0.0))
    focusers = [MapFocuser(wm.view, cfg, state, period=0.001, name="reference"),
                FastMapFocuser(wm.view, cfg, state, period=0.001, name="fast")]
    stop = threading.Event()
    readers = [Reader([f.focused_map for f in focusers], wm.view, stop) for _ in range(4)]
    threads = [threading.Thread(target=r.run, name=f"reader-{i}", daemon=True)
               for i, r in enumerate(readers)]
    with ThreadedRuntime(wm, sensors, focusers) as rt:
        for thread in threads:
            thread.start()
        time.sleep(RUN_S)
        stop.set()
        for thread in threads:
            thread.join(5.0)
    assert rt.errors == ()
    assert not any(t.is_alive() for t in threads)
    assert [e for r in readers for e in r.errors] == []
    reads = sum((r.reads for r in readers), Counter())
    torn_reads = sum((r.torn for r in readers), Counter())
    # Not vacuous: every sensor wrote many batches, and the maps were read many times.
    assert min(s.reads for s in sensors) >= 20
    assert all(reads[k] >= 50 for k in ("snapshot", "iteration", "of_type", "len",
                                        "world model")), reads
    assert +torn_reads == Counter(), f"torn reads {dict(torn_reads)} of {dict(reads)}"
    for f in focusers:  # and the maps end as one pass's result, not empty
        assert not torn(f.focused_map.snapshot().values())
        assert len(f.focused_map) == 4 * K
