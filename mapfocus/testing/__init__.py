"""Oracles and synthetic data for testing code built on mapfocus.

Not part of any layer's job, and not imported by any: reference
implementations that fast paths are checked against (differential tests),
and seeded made-up data with known answers.

* :func:`algorithm1` -- one iteration of the paper's Algorithm 1, in plain
  Python: the reference semantics of :class:`~mapfocus.focus.focuser.MapFocuser`.
* :func:`brute_force_focus` -- the ids IsLocal keeps, by the scalar metrics.
* :func:`synthetic_rows` -- rows of a made-up sweep with known effects, for
  the statistics, the report and the figures.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from mapfocus.focus.config import FocusConfig
from mapfocus.model.robotstate import RobotState
from mapfocus.model.worldobject import WorldObject

__all__ = ["algorithm1", "brute_force_focus", "synthetic_rows"]


def algorithm1(
    map_copy: Iterable[WorldObject],
    focused: dict[str, WorldObject],
    is_local: Callable[[WorldObject], bool],
) -> None:
    """One iteration of Algorithm 1's loop, in plain Python (reference semantics).

    ``map_copy`` is SerialCopy(Map); ``focused`` is the focused map, updated
    in place. Objects that have left the world model are deleted too, so that
    afterwards ``focused`` holds exactly the local objects of ``map_copy``.

    >>> from mapfocus.model.space import Point
    >>> objs = [WorldObject("a", "item", Point(0, 0)), WorldObject("b", "item", Point(9, 9))]
    >>> fm = {"gone": WorldObject("gone", "item", Point(0, 0))}
    >>> algorithm1(objs, fm, lambda o: o.location.x < 1)
    >>> sorted(fm)
    ['a']
    """
    seen: set[str] = set()
    for obj in map_copy:
        seen.add(obj.id)
        local = is_local(obj)
        if obj.id in focused and local:
            focused[obj.id] = obj  # Update
        elif obj.id in focused:
            del focused[obj.id]  # Delete
        elif local:
            focused[obj.id] = obj  # Insert
    for gone in [k for k in focused if k not in seen]:
        del focused[gone]


def brute_force_focus(
    snapshot: Mapping[str, WorldObject], focus: FocusConfig, state: RobotState
) -> set[str]:
    """``{o in snapshot : IsLocal(o, state)}`` by the scalar metrics: the oracle."""

    class _Ctx:
        def lookup(self, object_id: str) -> WorldObject | None:
            return snapshot.get(object_id)

    ctx = _Ctx()
    return {oid for oid, o in snapshot.items() if focus.is_local(o, state, ctx)}


def synthetic_rows(*, seed: int = 0, sizes: Iterable[int] = range(2, 11), seeds: int = 10,
                   focus_gain: float | Mapping[float | None, float] = 0.5,
                   trend: bool = True, parity: float = 0.0, noise: float = 0.12,
                   time_limit_s: float = 1500.0, fail_rate: float = 0.01,
                   compute_rates: Sequence[float | None] = (None,),
                   strengths: Sequence[float] = (1.0,),
                   ablations: Mapping[str, float] | None = None,
                   content_hash: str = "c0ffee" * 4, code_hash: str = "decade" * 4,
                   scenario: str = "foraging") -> list[dict[str, Any]]:
    """Seeded rows of a made-up sweep with known effects, for tests and trials.

    Focus on multiplies times by ``1 - gain * strength * (robots - 1) / 10``: an
    advantage that grows with the team (``focus_gain`` a number, or one per
    compute rate; negative: focus hurts). ``trend``: completion ``2400/robots +
    300`` s (else 900 s at every size); ``parity``: odd teams take ``1 + parity``
    times as long. Times are log-normal (``noise``); a time beyond
    ``time_limit_s``, and a fraction ``fail_rate`` of runs, are censored (None).
    ``ablations`` maps a label to the fraction of the gain left with that
    mechanism off.

    >>> rows = synthetic_rows(seeds=2, sizes=[2, 3])
    >>> len(rows), sorted(rows[0])[:4]
    (8, ['ablation', 'behaviour_switches', 'code_hash', 'completion_s'])
    """
    rng = np.random.default_rng(seed)
    out: list[dict[str, Any]] = []
    labels: dict[str, float] = {"": 1.0, **(ablations or {})}
    gain_of: Callable[[float | None], float] = (
        (lambda _r: float(focus_gain)) if not isinstance(focus_gain, Mapping)
        else (lambda r: float(focus_gain.get(r, 0.0))))
    for lab, keep in labels.items():
        for rate in compute_rates:
            for n in sizes:
                for sd in range(seeds):
                    for focus, strength in [("off", None)] + [("on", s) for s in strengths]:
                        g = gain_of(rate) * keep * (strength or 0.0) if focus == "on" else 0.0
                        factor = max(0.05, 1.0 - g * (n - 1) / 10.0)
                        first = (60.0 + 240.0 / n) * factor * rng.lognormal(0, noise)
                        comp = (2400.0 / n + 300.0 if trend else 900.0) * factor
                        comp *= (1.0 + parity if n % 2 else 1.0) * rng.lognormal(0, noise)
                        failed = rng.random() < fail_rate
                        first_s = None if failed or first > time_limit_s else round(first, 2)
                        comp_s = None if failed or comp > time_limit_s else round(comp, 2)
                        sim = comp_s if comp_s is not None else time_limit_s
                        rate_pm = (2.0 + 0.2 * n) if focus == "on" else (4.0 + 0.5 * n)
                        rate_pm *= 1.0 - 0.3 * (strength or 0.0) if focus == "on" else 1.0
                        switches = int(rng.poisson(rate_pm * n * sim / 60.0))
                        pucks = 10
                        delivered = pucks if comp_s is not None else int(
                            rng.integers(0 if first_s is None else 1, pucks))
                        key = f"{lab}|{rate}|{n}|{sd}|{focus}|{strength}|{seed}"
                        out.append({
                            "content_hash": content_hash, "code_hash": code_hash,
                            "scenario": scenario, "seed": sd, "robots": n, "focus": focus,
                            "strength": strength, "compute_rate": rate, "ablation": lab,
                            "pucks": pucks, "delivered": delivered,
                            "first_delivery_s": first_s, "completion_s": comp_s,
                            "time_limit_s": time_limit_s, "sim_time_s": sim,
                            "timed_out": comp_s is None, "messages": int(rng.poisson(40 * n)),
                            "behaviour_switches": switches, "violations": 0,
                            "trace_sha256": hashlib.sha256(key.encode()).hexdigest(),
                            "wall_s": round(float(rng.uniform(0.5, 2.0)), 3)})
    return out
