"""The robustness table of issue 13: each fault scenario against the fault-free runs.

:func:`robustness_rows` takes the flat rows of a results store (one dict per
run, as :meth:`mapfocus.experiments.store.ResultStore.rows` gives them) and
returns one :class:`RobustnessRow` per (scenario, team size, setting), the
fault-free *baseline* scenario (``foraging`` by default) first;
:func:`robustness_table` renders them as Markdown (``mapfocus robustness DB``).

For each row:

* ``runs``, ``completed`` (runs with a completion time) and the completion
  rate; ``violations``, the sum of the runs' refused violations;
* ``stalls``: runs that timed out with every robot idle for more than
  ``stall_s`` simulated seconds at the end (``idle_at_end_s``), a deadlock
  suspicion: a robust team either completes or times out still acting;
* the Kaplan-Meier median of the completion time, censored at the time
  limit (None, shown "> limit", when the curve never falls to 1/2);
* the median *paired* difference of completion time against the baseline run
  of the same seed, team size and setting (a censored run counts as its time
  limit), with the kind of bound that censoring makes it (:class:`Bound`) and
  how many seeds were paired (blank for the baseline itself);
* the criterion of the leader-stopped fault: completion rate >= 95%;
* partners released: of the robots that had a robot as partner when a fault
  stopped it (the run summary's ``partner_release``), how many gave it up
  before the run ended, and the longest time they took: the supporter's
  return to searching within its timeout (blank with no such partner;
  "not recorded" for runs stored before the field existed).

A *setting* is what else a run was keyed by: focus, focus strength, ablation
label, compute rate and the other overrides (``extra``). Runs of different
settings are never pooled: each gets its own rows (with a ``setting`` column
when the store holds several). A fault run is paired with the baseline runs
of its setting, fault parameters (overrides named ``faults.…``) left out,
since the fault-free scenario has no faults to vary.

Refused (:class:`RobustnessError`): no rows, no baseline rows, rows of several
code hashes (pick one with ``code_hash``, a prefix), and a scenario whose
runs come from several content hashes (its files changed between sweeps:
those runs are different experiments).

>>> def run(scenario, seed, done, **kw):
...     return {"content_hash": "c-" + scenario, "code_hash": "k1", "scenario": scenario,
...             "robots": 4, "seed": seed, "focus": "on", "strength": 1.0, "extra": {},
...             "completion_s": done, "timed_out": done is None, "time_limit_s": 100.0,
...             "violations": 0, "idle_at_end_s": kw.get("idle", 0.0)}
>>> rows = [run("foraging", 1, 40.0), run("foraging", 2, 50.0),
...         run("loss", 1, 60.0), run("loss", 2, None, idle=80.0)]
>>> print(robustness_table(rows))  # doctest: +NORMALIZE_WHITESPACE
| scenario | robots | runs | completed | completion rate | refused violations | stalls |
  median completion (s) | paired Δ median (s) | seeds paired | partners released |
  completes >= 95% |
|---|---|---|---|---|---|---|---|---|---|---|---|
| foraging (baseline) | 4 | 2 | 2 | 100.0% | 0 | 0 | 45.0 | — | — | not recorded | yes |
| loss | 4 | 2 | 1 | 50.0% | 0 | 1 | 60.0 | at least 35.0 | 2 | not recorded | no |
<BLANKLINE>
"""

from __future__ import annotations

import enum
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, TypeAlias

import numpy as np

from mapfocus.diagnostics import did_you_mean
from mapfocus.errors import MapFocusError
from mapfocus.experiments import stats
from mapfocus.experiments.report import ablation_label, times
from mapfocus.experiments.store import params_key

__all__ = [
    "DEFAULT_BASELINE",
    "DEFAULT_STALL_S",
    "REQUIRED_FIELDS",
    "Bound",
    "RobustnessError",
    "RobustnessRow",
    "robustness_rows",
    "robustness_table",
]

Row: TypeAlias = Mapping[str, Any]

#: The fault-free scenario's name (``name:`` of scenarios/foraging.yaml).
DEFAULT_BASELINE = "foraging"
#: Idle seconds at the end of a timed-out run above which it counts as a stall.
DEFAULT_STALL_S = 60.0
#: The completion rate of the leader-stopped criterion (issue 13, point 2).
CRITERION = 0.95
#: Fields every row must have (a store of mapfocus experiment always has them).
REQUIRED_FIELDS = ("content_hash", "code_hash", "scenario", "robots", "seed", "time_limit_s")


class RobustnessError(MapFocusError):
    """Rows from which no robustness table can be made (the message says why)."""


class Bound(enum.Enum):
    """What censoring makes of a median paired difference.

    A run censored at its limit ``L`` completes at some unknown time ``>= L``.
    Counted as ``L``, a censored *fault* run makes its pair's difference a
    lower bound, a censored *baseline* run an upper bound, and a pair censored
    on both sides says nothing either way. The median is monotone in each
    value, so the median of lower bounds (and exact values) is a lower bound.
    """

    EXACT = ""
    AT_LEAST = "at least "
    AT_MOST = "at most "
    UNKNOWN = "bounds unknown: "


@dataclass(frozen=True)
class RobustnessRow:
    """One line of the table (see the module's docstring for each field)."""

    scenario: str
    robots: int
    setting: str
    baseline: bool
    runs: int
    completed: int
    violations: int
    stalls: int
    stalls_unknown: int
    median_s: float | None
    limit_s: float
    paired_median_s: float | None
    paired_bound: Bound
    seeds_paired: int
    #: Partners of stopped robots, those that gave them up, the longest wait
    #: (s), and whether any run of the line predates ``partner_release``.
    partners: int = 0
    released: int = 0
    release_max_s: float | None = None
    release_unrecorded: bool = False

    @property
    def rate(self) -> float:
        """Completed runs over runs."""
        return self.completed / self.runs

    @property
    def meets_criterion(self) -> bool:
        """Completion rate >= 95% (the leader-stopped criterion of issue 13)."""
        return self.rate >= CRITERION - 1e-12


# --------------------------------------------------------------------------- checks

def _checked(rows: Iterable[Row], code_hash: str | None) -> list[Row]:
    """The rows of the one code hash (starting with ``code_hash`` if given)."""
    rows = list(rows)
    if not rows:
        raise RobustnessError("no runs in the results store")
    for r in rows:
        missing = [f for f in REQUIRED_FIELDS if r.get(f) is None]
        if missing:
            raise RobustnessError(f"a run (seed {r.get('seed')}, scenario {r.get('scenario')}) "
                                  f"lacks {', '.join(missing)}: not a row of mapfocus experiment")
        bad = _mistyped(r)
        if bad:
            raise RobustnessError(f"a run (seed {r.get('seed')}, scenario {r.get('scenario')}) "
                                  f"has {bad}: not a row of mapfocus experiment")
    if code_hash is not None:
        rows = [r for r in rows if str(r["code_hash"]).startswith(code_hash)]
        if not rows:
            raise RobustnessError(f"no runs of code hash {code_hash}...")
    codes: dict[str, set[str]] = {}
    for r in rows:
        codes.setdefault(str(r["code_hash"]), set()).add(str(r["scenario"]))
    if len(codes) > 1:
        held = "; ".join(f"{c[:16]} ({', '.join(sorted(s))})" for c, s in sorted(codes.items()))
        raise RobustnessError(f"the runs come from {len(codes)} code hashes, and runs of "
                              f"different code are never compared: {held}; pick one with "
                              "--code-hash PREFIX")
    contents: dict[str, set[str]] = {}
    for r in rows:
        contents.setdefault(str(r["scenario"]), set()).add(str(r["content_hash"]))
    for name, hashes in sorted(contents.items()):
        if len(hashes) > 1:
            raise RobustnessError(
                f"scenario {name!r} has runs of {len(hashes)} content hashes "
                f"({', '.join(sorted(h[:16] for h in hashes))}): its files changed between "
                "sweeps, so they are different experiments; store them apart")
    return rows


def _mistyped(row: Row) -> str | None:
    """The first field of ``row`` whose value is not of its kind, said, or None."""
    def number(v: Any) -> bool:
        return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)

    for name in ("robots", "seed"):
        if not isinstance(row[name], int) or isinstance(row[name], bool):
            return f"{name} {row[name]!r}, not an integer"
    if not number(row["time_limit_s"]) or row["time_limit_s"] <= 0:
        return f"time_limit_s {row['time_limit_s']!r}, not a time"
    for name in ("completion_s", "idle_at_end_s", "violations"):
        if row.get(name) is not None and not number(row[name]):
            return f"{name} {row[name]!r}, not a number"
    release = row.get("partner_release")
    if release is not None and not (isinstance(release, list) and all(
            isinstance(r, Mapping) and (r.get("after_s") is None or number(r["after_s"]))
            for r in release)):
        return f"partner_release {release!r}, not a list of release records"
    return None


# --------------------------------------------------------------------------- settings

def _setting(row: Row, *, pairing: bool = False) -> str:
    """The row's setting as canonical JSON; ``pairing``: fault overrides left out."""
    extra = dict(row.get("extra") or {})
    if pairing:
        extra = {k: v for k, v in extra.items() if not str(k).startswith("faults.")}
    return params_key({"focus": row.get("focus"), "strength": row.get("strength"),
                       "ablation": ablation_label(row), "compute_rate": row.get("compute_rate"),
                       "extra": extra})


def _setting_label(row: Row) -> str:
    """A setting in words: ``focus on, strength 1`` and whatever else is set."""
    parts = [f"focus {row.get('focus')}"]
    if row.get("strength") is not None:
        parts.append(f"strength {float(row['strength']):g}")
    if ablation_label(row):
        parts.append(f"ablation {ablation_label(row)!r}")
    if row.get("compute_rate") is not None:
        parts.append(f"compute rate {float(row['compute_rate']):g}")
    parts += [f"{k}={v}" for k, v in sorted(dict(row.get("extra") or {}).items())]
    return ", ".join(parts)


# --------------------------------------------------------------------------- measures

def _censored_time(row: Row) -> tuple[float, bool]:
    """Completion time (its limit if censored) and whether it completed."""
    t, e = times([row], "completion_s")
    return float(t[0]), bool(e[0])


def _paired(cell: Sequence[Row], base: Sequence[Row]) -> tuple[float | None, Bound, int]:
    """Median paired difference (cell - baseline, same seed), its bound, the pairs."""
    by_seed = {int(r["seed"]): r for r in base}
    diffs, low, high = [], False, False
    for r in cell:
        b = by_seed.get(int(r["seed"]))
        if b is None:
            continue
        (tf, ef), (tb, eb) = _censored_time(r), _censored_time(b)
        diffs.append(tf - tb)
        low, high = low or not ef, high or not eb
    if not diffs:
        return None, Bound.EXACT, 0
    bound = (Bound.UNKNOWN if low and high else Bound.AT_LEAST if low
             else Bound.AT_MOST if high else Bound.EXACT)
    return float(np.median(diffs)), bound, len(diffs)


def _stalls(cell: Sequence[Row], stall_s: float) -> tuple[int, int]:
    """Timed-out runs idle for more than ``stall_s`` at the end, and those not
    telling (stored before ``idle_at_end_s`` was recorded)."""
    out = [r for r in cell if r.get("completion_s") is None]
    unknown = sum(1 for r in out if r.get("idle_at_end_s") is None)
    stalls = sum(1 for r in out if r.get("idle_at_end_s") is not None
                 and float(r["idle_at_end_s"]) > stall_s)
    return stalls, unknown


def _releases(cell: Sequence[Row]) -> tuple[int, int, float | None, bool]:
    """Partners of stopped robots, those released, the longest wait, and
    whether a run lacks the record (see the module's docstring)."""
    records = [rec for r in cell for rec in (r.get("partner_release") or ())]
    waits = [float(rec["after_s"]) for rec in records if rec.get("after_s") is not None]
    unrecorded = any(r.get("partner_release") is None for r in cell)
    return len(records), len(waits), max(waits, default=None), unrecorded


def _line(cell: Sequence[Row], base: Sequence[Row], *, is_base: bool, label: str,
          stall_s: float) -> RobustnessRow:
    first = cell[0]
    t, e = times(cell, "completion_s")
    median, bound, paired = _paired(cell, base)
    stalls, unknown = _stalls(cell, stall_s)
    partners, released, longest, unrecorded = _releases(cell)
    return RobustnessRow(
        scenario=str(first["scenario"]), robots=int(first["robots"]), setting=label,
        baseline=is_base, runs=len(cell), completed=int(e.sum()),
        violations=sum(int(r.get("violations") or 0) for r in cell), stalls=stalls,
        stalls_unknown=unknown, median_s=stats.km_median(t, e),
        limit_s=min(float(r["time_limit_s"]) for r in cell), paired_median_s=median,
        paired_bound=bound, seeds_paired=paired, partners=partners, released=released,
        release_max_s=longest, release_unrecorded=unrecorded)


def robustness_rows(rows: Iterable[Row], *, baseline: str = DEFAULT_BASELINE,
                    code_hash: str | None = None,
                    stall_s: float = DEFAULT_STALL_S) -> list[RobustnessRow]:
    """The table's lines: the baseline's first, then every other scenario by
    name, each by setting and team size (see the module's docstring)."""
    rows = _checked(rows, code_hash)
    names = sorted({str(r["scenario"]) for r in rows})
    if baseline not in names:
        hint = did_you_mean(baseline, names)
        raise RobustnessError(f"no runs of the baseline scenario {baseline!r} in the store "
                              f"(it holds {', '.join(names)}): name the fault-free scenario "
                              "with --baseline NAME, or sweep it with the same seeds and team "
                              "sizes" + (f"; {hint}" if hint else ""))
    cells: dict[tuple[int, str, str, int], list[Row]] = {}
    for r in rows:
        name = str(r["scenario"])
        key = (0 if name == baseline else 1, name, _setting(r), int(r["robots"]))
        cells.setdefault(key, []).append(r)
    base = {(s, n): cells[(0, baseline, s, n)] for (b, _, s, n) in cells if b == 0}
    out = []
    for key in sorted(cells, key=lambda k: (k[0], k[1], k[2], k[3])):
        cell = cells[key]
        pair_key = _setting(cell[0], pairing=True)
        out.append(_line(cell, base.get((pair_key, key[3]), []), is_base=key[0] == 0,
                         label=_setting_label(cell[0]), stall_s=stall_s))
    return out


# --------------------------------------------------------------------------- Markdown

def _seconds(x: float) -> str:
    return f"{x:.1f}"


def _cells(line: RobustnessRow, with_setting: bool) -> list[str]:
    name = line.scenario + (" (baseline)" if line.baseline else "")
    stalls = str(line.stalls) + (f" (+{line.stalls_unknown} unknown)"
                                 if line.stalls_unknown else "")
    median = (f"> {line.limit_s:g}" if line.median_s is None else _seconds(line.median_s))
    # The baseline against itself says nothing: its paired cells are blank.
    paired = ("—" if line.baseline or line.paired_median_s is None
              or math.isnan(line.paired_median_s)
              else line.paired_bound.value + _seconds(line.paired_median_s))
    seeds = "—" if line.baseline else str(line.seeds_paired)
    return [name, *([line.setting] if with_setting else []), str(line.robots), str(line.runs),
            str(line.completed), f"{100.0 * line.rate:.1f}%", str(line.violations), stalls,
            median, paired, seeds, _released_cell(line), "yes" if line.meets_criterion else "no"]


def _released_cell(line: RobustnessRow) -> str:
    """``released/partners, max X s``; blank without partners."""
    if line.partners == 0:
        return "not recorded" if line.release_unrecorded else "—"
    longest = "" if line.release_max_s is None else f", max {_seconds(line.release_max_s)} s"
    return f"{line.released}/{line.partners}{longest}" + (
        " (+ runs not recorded)" if line.release_unrecorded else "")


def robustness_table(rows: Iterable[Row], *, baseline: str = DEFAULT_BASELINE,
                     code_hash: str | None = None, stall_s: float = DEFAULT_STALL_S) -> str:
    """:func:`robustness_rows` as a Markdown table (a ``setting`` column only
    when the rows hold several settings)."""
    lines = robustness_rows(rows, baseline=baseline, code_hash=code_hash, stall_s=stall_s)
    with_setting = len({ln.setting for ln in lines}) > 1
    header = ["scenario", *(["setting"] if with_setting else []), "robots", "runs",
              "completed", "completion rate", "refused violations", "stalls",
              "median completion (s)", "paired Δ median (s)", "seeds paired",
              "partners released", "completes >= 95%"]
    body = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    body += ["| " + " | ".join(_cells(ln, with_setting)) + " |" for ln in lines]
    return "\n".join(body) + "\n"
