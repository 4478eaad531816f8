"""Sweeps: many runs of one scenario, on all cores or on a Dask cluster,
stored as they finish, resumable.

The three steps are plain functions:

* :func:`plan` turns a scenario :class:`~mapfocus.experiments.bundle.Bundle` and the
  values to sweep into :class:`RunTask` objects, one per combination. A task
  carries the bundle's file *contents*, not paths, so it runs anywhere.
* :func:`run_task` runs one task and returns its summary and provenance. It
  is a pure function of the task: the result does not depend on the
  machine, the process or the order tasks run in (provenance aside, see
  :data:`mapfocus.experiments.store.PROVENANCE_FIELDS`).
* :func:`sweep` runs the tasks not yet in a
  :class:`~mapfocus.experiments.store.ResultStore` -- serially, in local worker
  processes (the default, one per core) or on Dask -- and stores each result
  in its own transaction as it arrives, so an interrupted sweep resumes
  where it stopped.

>>> import os, tempfile
>>> from mapfocus.experiments.bundle import bundle_scenario
>>> from mapfocus.experiments.store import ResultStore
>>> tasks = plan(bundle_scenario("scenarios/foraging.yaml"), team_sizes=[2], seeds=[1, 2],
...              focus=["on", "off"], extra={"time_limit": 2.0})
>>> [(t.params.robots, t.params.seed, t.params.focus) for t in tasks]
[(2, 1, 'on'), (2, 1, 'off'), (2, 2, 'on'), (2, 2, 'off')]
>>> with tempfile.TemporaryDirectory() as tmp, ResultStore(os.path.join(tmp, "r.db")) as st:
...     first = sweep(tasks, st, workers=1, progress=False)
...     again = sweep(tasks, st, workers=1, progress=False)
...     (first.ran, first.skipped), (again.ran, again.skipped), len(st)
((4, 0), (0, 4), 4)
"""

from __future__ import annotations

import inspect
import itertools
import os
import signal
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from typing import Any

from mapfocus.errors import MapFocusError
from mapfocus.experiments.bundle import Bundle
from mapfocus.experiments.store import (
    ResultStore,
    RunKey,
    code_hash,
    code_identity,
    params_key,
    provenance,
)

__all__ = [
    "CodeMismatchError",
    "RunParams",
    "RunTask",
    "SweepReport",
    "parse_int_list",
    "parse_seeds",
    "plan",
    "run_task",
    "sweep",
]

#: Parameters every task has; anything else a run overrides goes in ``extra``.
PARAMS = ("robots", "seed", "focus", "strength")


class CodeMismatchError(MapFocusError):
    """A worker runs other mapfocus sources than the sweep that planned the task."""


@dataclass(frozen=True)
class RunParams:
    """One run's parameters: team size, seed, focus ``'on'``/``'off'``,
    focus strength, and ``extra``: any other keyword of
    :meth:`~mapfocus.lang.scenario.Scenario.with_overrides` (e.g. ``time_limit``,
    ``compute_rate``) with a JSON value."""

    robots: int
    seed: int
    focus: str
    strength: float | None
    extra: Mapping[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        """The parameters as the JSON-able dict the store keys runs by."""
        return {"robots": self.robots, "seed": self.seed, "focus": self.focus,
                "strength": self.strength, "extra": dict(self.extra)}


@dataclass(frozen=True)
class RunTask:
    """Everything one run needs: the scenario's files, the parameters and
    the identity of the code that planned it (checked by the worker)."""

    bundle: Bundle
    params: RunParams
    code: Mapping[str, Any]

    @property
    def key(self) -> RunKey:
        """The task's key in a :class:`~mapfocus.experiments.store.ResultStore`."""
        return RunKey(self.bundle.content_hash, code_hash(self.code),
                      params_key(self.params.as_dict()))


# -- parsing the command line's lists --------------------------------------------

def parse_int_list(text: str) -> list[int]:
    """Integers written as a comma list of numbers and inclusive ranges.

    >>> parse_int_list("2-5,8")
    [2, 3, 4, 5, 8]
    >>> parse_int_list("2,4,6")
    [2, 4, 6]
    """
    out: list[int] = []
    for part in text.split(","):
        part = part.strip()
        lo, sep, hi = part.partition("-")
        try:
            values = range(int(lo), int(hi) + 1) if sep else range(int(part), int(part) + 1)
        except ValueError:
            raise ValueError(f"not an integer or a range A-B: {part!r}") from None
        if sep and int(hi) < int(lo):
            raise ValueError(f"empty range: {part!r}")
        out.extend(v for v in values if v not in out)
    return out


def parse_seeds(text: str) -> list[int]:
    """Seeds: a single number ``N`` means the ``N`` seeds ``1..N``; a range
    ``A-B`` or a comma list means exactly those (``7-7`` is seed 7 alone).

    >>> parse_seeds("5"), parse_seeds("3-5"), parse_seeds("7,9")
    ([1, 2, 3, 4, 5], [3, 4, 5], [7, 9])
    """
    text = text.strip()
    if text.isdigit():
        n = int(text)
        if n < 1:
            raise ValueError("--seeds N needs N >= 1")
        return list(range(1, n + 1))
    return parse_int_list(text)


# -- planning --------------------------------------------------------------------

def _focus_value(v: str | bool) -> str:
    if isinstance(v, bool):
        return "on" if v else "off"
    if v not in ("on", "off"):
        raise ValueError(f"focus is 'on' or 'off', not {v!r}")
    return v


def _override_names() -> set[str]:
    from mapfocus.lang.scenario import Scenario

    return set(inspect.signature(Scenario.with_overrides).parameters) - {"self"}


def plan(bundle: Bundle, *, team_sizes: Iterable[int], seeds: Iterable[int],
         focus: Iterable[str | bool] | None = None, strengths: Iterable[float] | None = None,
         extra: Mapping[str, Any] | None = None,
         vary: Mapping[str, Sequence[Any]] | None = None) -> list[RunTask]:
    """One :class:`RunTask` per combination of ``team_sizes``, ``seeds``,
    ``focus`` (``'on'``/``'off'`` or booleans) and ``strengths`` (None: the
    scenario file's setting) and of the values listed in ``vary`` (e.g.
    ``{"compute_rate": [10, 100]}``); ``extra`` holds overrides every run
    shares (e.g. ``{"time_limit": 20.0}``). Keys of ``extra`` and ``vary``
    are keywords of :meth:`~mapfocus.lang.scenario.Scenario.with_overrides`.

    Every value of ``extra`` and ``vary`` is typed by the parameter it sets
    (:mod:`mapfocus.experiments.overrides`): a
    :class:`~mapfocus.experiments.overrides.RawValue` (command-line text) is
    parsed, anything else checked, so ``10`` and ``10.0`` are one run and a
    string for a list parameter (``focus_exempt="item"``) is refused rather
    than taken apart into characters. A dotted name reaches a parameter of
    a mapping keyword (``faults.cut.for`` is ``faults={"cut": {"for": ...}}``).

    Tasks come seed by seed (all team sizes and conditions of seed 1, then
    of seed 2, ...), so a sweep stopped early holds balanced data. Every
    combination is checked here (a ``ValueError`` before anything runs).
    """
    from mapfocus.lang.scenario import load_scenario

    allowed = _override_names() - set(PARAMS)
    fixed = dict(extra or {})
    varied = {k: list(v) for k, v in (vary or {}).items()}
    for name in [*fixed, *varied]:
        if name not in allowed and not _reaches(name, allowed):
            raise ValueError(f"unknown override {name!r}; known: {', '.join(sorted(allowed))}")
    with tempfile.TemporaryDirectory(prefix="mapfocus-plan-") as tmp:
        base = load_scenario(bundle.materialize(tmp))
        # Typed by the parameter each sets (20 and 20.0 one key; a word for
        # a list parameter refused, not taken apart into characters).
        fixed = {k: _checked(base, k, v) for k, v in fixed.items()}
        varied = {k: [_checked(base, k, v) for v in vs] for k, vs in varied.items()}
    focuses = ([_focus_value(f) for f in focus] if focus is not None
               else [_focus_value(base.focus.enabled)])
    strength_values: list[float | None] = (
        [float(s) for s in strengths] if strengths is not None
        else [None if base.focus.strength is None else float(base.focus.strength)])
    sizes, seed_list = list(team_sizes), list(seeds)
    if not (sizes and seed_list and focuses and strength_values and all(varied.values())):
        raise ValueError("nothing to run: every list of values must be non-empty")
    code = code_identity()
    tasks: list[RunTask] = []
    seen: set[str] = set()
    names = list(varied)
    for seed, robots, on, strength, combo in itertools.product(
            seed_list, sizes, focuses, strength_values, itertools.product(*varied.values())):
        params = RunParams(robots, seed, on, strength, {**fixed, **dict(zip(names, combo,
                                                                            strict=True))})
        key = params_key(params.as_dict())  # also rejects values JSON cannot hold
        if key in seen:
            continue
        seen.add(key)
        # Fail now, not in a worker an hour from now.
        _fits(_apply(base, params), params, bundle.scenario)
        tasks.append(RunTask(bundle, params, code))
    return tasks


def _fits(scenario: Any, params: RunParams, name: str) -> None:
    """Raise the run's :class:`~mapfocus.model.layout.LayoutError` (named by
    the scenario file ``name``) if its team or items cannot be laid out: the
    simulator's own seeded draws, so a combination (say 500 robots, or 900
    items) that the run would refuse is refused before any run starts."""
    from mapfocus.model import layout

    problem = layout.check(scenario)
    if problem is not None:
        shown = ", ".join(f"{k}={v}" for k, v in
                          {"robots": params.robots, "seed": params.seed, **params.extra}.items())
        raise layout.LayoutError(name, f"{problem.reason} (the run with {shown}); ask for "
                                 "fewer or smaller ones, or a larger arena", part=problem.part)


def _reaches(name: str, allowed: set[str]) -> bool:
    """Whether a dotted ``name`` (``faults.NAME.PARAM``) reaches a parameter:
    its head is a keyword of ``with_overrides``, or that takes ``**kwargs``."""
    from mapfocus.lang.scenario import Scenario

    head, dot, _ = name.partition(".")
    if not dot:
        return False
    params = inspect.signature(Scenario.with_overrides).parameters.values()
    return head in allowed or any(p.kind is p.VAR_KEYWORD for p in params)


def _checked(base: Any, name: str, value: Any) -> Any:
    """``value`` typed and checked for override ``name`` (see
    :mod:`mapfocus.experiments.overrides`); the object types of
    ``focus_exempt`` must be the rule file's."""
    from mapfocus.experiments.overrides import check_focus_exempt, typed

    value = typed(value, name, base)
    if name == "focus_exempt":
        check_focus_exempt(value, _object_types(base))
    return value


def _object_types(scenario: Any) -> set[str]:
    from mapfocus.lang.rules import load_rules

    return set(load_rules(scenario.rules).types.object_types)


def _apply(scenario: Any, params: RunParams) -> Any:
    return scenario.with_overrides(robots=params.robots, seed=params.seed,
                                   focus=params.focus == "on", strength=params.strength,
                                   **_nested(params.extra, _override_names()))


def _nested(extra: Mapping[str, Any], named: set[str]) -> dict[str, Any]:
    """``extra`` as keywords: a dotted name whose head is a keyword of its own
    (``faults.stop1.at`` for a ``faults`` keyword) becomes a nested mapping
    (``faults={"stop1": {"at": ...}}``); any other name is passed as it is.

    >>> _nested({"items": 3, "faults.a.at": 5.0, "faults.a.for": 2.0}, {"items", "faults"})
    {'items': 3, 'faults': {'a': {'at': 5.0, 'for': 2.0}}}
    """
    out: dict[str, Any] = {}
    for name, value in extra.items():
        head, dot, rest = name.partition(".")
        if not dot or head not in named:
            out[name] = value
            continue
        node = out.setdefault(head, {})
        *path, last = rest.split(".")
        for step in path:
            node = node.setdefault(step, {})
        node[last] = value
    return out


# -- running one task ------------------------------------------------------------

def run_task(task: RunTask) -> dict[str, Any]:
    """Run ``task`` and return ``{"summary": ..., "provenance": ...}``.

    The bundle is written to a fresh temporary folder, loaded, overridden
    with the task's parameters and run; py_trees' process-global blackboard
    is cleared first, so earlier runs in the same process leave no trace.
    Raises :class:`CodeMismatchError` if this process's mapfocus sources
    differ from those that planned the task (e.g. a remote worker with
    another install).
    """
    import py_trees

    from mapfocus.lang.scenario import load_scenario
    from mapfocus.sim.run import run_scenario

    started, t0 = time.time(), time.perf_counter()
    mine = code_identity()["sources_sha256"]
    if mine != task.code.get("sources_sha256"):
        raise CodeMismatchError(
            f"this worker runs other mapfocus sources ({mine[:12]}) than the sweep that "
            f"planned the task ({str(task.code.get('sources_sha256'))[:12]}); install the "
            "same mapfocus on every worker")
    py_trees.blackboard.Blackboard.clear()
    with tempfile.TemporaryDirectory(prefix="mapfocus-run-") as tmp:
        scenario = _apply(load_scenario(task.bundle.materialize(tmp)), task.params)
        summary = run_scenario(scenario).summary()
    return {"summary": summary,
            "provenance": provenance(started=started, finished=time.time(),
                                     task_wall_s=time.perf_counter() - t0,
                                     worker=_dask_worker())}


def _dask_worker() -> str | None:
    if "distributed" not in sys.modules:
        return None
    from distributed import get_worker

    try:
        return str(get_worker().address)
    except ValueError:  # not inside a Dask worker
        return None


# -- sweeping --------------------------------------------------------------------

@dataclass
class SweepReport:
    """What :func:`sweep` did: ``total`` distinct tasks, ``skipped`` (already
    stored), ``ran`` (run and stored now), ``stored_meanwhile`` (run, but
    stored first by another sweep sharing the store: not stored twice),
    ``failures`` (parameters and error text of tasks that raised; not
    stored, so a re-run retries them), ``wall_s`` and the ``engine`` used."""

    total: int = 0
    skipped: int = 0
    ran: int = 0
    stored_meanwhile: int = 0
    failures: list[tuple[RunParams, str]] = field(default_factory=list)
    wall_s: float = 0.0
    engine: str = ""

    @property
    def runs_per_s(self) -> float:
        """Runs completed per second of this sweep's wall time."""
        done = self.ran + self.stored_meanwhile
        return done / self.wall_s if self.wall_s > 0 else 0.0

    def __str__(self) -> str:
        meanwhile = (f"{self.stored_meanwhile} stored meanwhile by another sweep, "
                     if self.stored_meanwhile else "")
        return (f"{self.ran} runs stored, {self.skipped} already stored, {meanwhile}"
                f"{len(self.failures)} failed, of {self.total} ({self.engine}; "
                f"{self.wall_s:.1f} s, {self.runs_per_s:.2f} runs/s)")


def sweep(tasks: Iterable[RunTask], store: ResultStore, *, workers: int | None = None,
          dask: str | None = None, progress: bool = True) -> SweepReport:
    """Run the ``tasks`` not yet in ``store`` and store each result as it
    arrives, each in its own transaction.

    ``workers``: how many runs at once (default: one per core). With
    ``dask=None`` they are local worker processes (spawned, not forked);
    ``workers=1`` runs in this process, in order. ``dask="local"`` starts a
    ``dask.distributed.LocalCluster`` on loopback with ``workers`` worker
    processes; ``dask="tcp://host:port"`` sends the runs to that existing
    scheduler's workers (which need the same mapfocus installed, and no
    shared disk). ``progress`` shows a tqdm bar on stderr (done/total, runs
    per second, time left).

    A task that raises is counted in ``failures`` and not stored; a ``KeyboardInterrupt`` stops
    the workers and propagates, everything stored so far staying stored.
    """
    from tqdm import tqdm

    t0 = time.perf_counter()
    report = SweepReport()
    todo: list[RunTask] = []
    seen: set[RunKey] = set()
    for task in tasks:
        key = task.key
        if key in seen:
            continue
        seen.add(key)
        if store.has(key):
            report.skipped += 1
        else:
            todo.append(task)
    report.total = len(seen)
    n = max(1, workers if workers is not None else (os.cpu_count() or 1))
    report.engine = (f"dask {dask}" if dask else "serial" if n == 1
                     else f"{n} local processes")
    bar = tqdm(total=report.total, initial=report.skipped, unit="run", file=sys.stderr,
               disable=not progress, dynamic_ncols=True, smoothing=0.1,
               bar_format="{l_bar}{bar}| {n_fmt}/{total_fmt} runs "
                          "[{elapsed}<{remaining}, {rate_noinv_fmt}{postfix}]")
    recorded: set[str] = set()

    def record(task: RunTask, result: dict[str, Any] | None, error: BaseException | None) -> None:
        if error is not None:
            report.failures.append((task.params, f"{type(error).__name__}: {error}"))
            bar.set_postfix(failed=len(report.failures), refresh=False)
        else:
            assert result is not None
            first = task.bundle.content_hash not in recorded
            recorded.add(task.bundle.content_hash)
            # False: another sweep sharing the store stored this key while
            # this one ran it; counted apart, so "N runs stored" is what
            # this sweep really inserted.
            if store.put(task.key, result["summary"], result["provenance"],
                         bundle=task.bundle if first else None,
                         code=task.code if first else None):
                report.ran += 1
            else:
                report.stored_meanwhile += 1
        bar.update(1)

    try:
        if not todo:
            pass
        elif dask is not None:
            _run_dask(todo, record, dask, n if workers is not None else None)
        elif n == 1:
            for task in todo:
                try:
                    result = run_task(task)
                except Exception as exc:
                    record(task, None, exc)
                else:
                    record(task, result, None)
        else:
            _run_processes(todo, record, min(n, len(todo)))
    finally:
        bar.close()
        report.wall_s = time.perf_counter() - t0
    return report


_Record = Callable[[RunTask, "dict[str, Any] | None", "BaseException | None"], None]


def _worker_init(parent: int) -> None:
    # Ctrl-C is the parent's to handle (it stops the pool); a worker whose
    # parent died (kill -9) exits instead of finishing work nobody stores.
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)
    threading.Thread(target=watch, daemon=True, name="mapfocus-parent-watch").start()


def _run_processes(todo: list[RunTask], record: _Record, n: int) -> None:
    import multiprocessing

    pool = ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_worker_init, initargs=(os.getpid(),))
    futures: dict[Future[dict[str, Any]], RunTask] = {}
    try:
        futures = {pool.submit(run_task, task): task for task in todo}
        for fut in as_completed(futures):
            exc = fut.exception()
            record(futures[fut], None if exc is not None else fut.result(), exc)
    except BaseException:
        for fut in futures:
            fut.cancel()
        # Runs in flight are lost anyway: stop them now rather than wait.
        for proc in list(getattr(pool, "_processes", {}).values()):
            proc.terminate()
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def _run_dask(todo: list[RunTask], record: _Record, address: str, n: int | None) -> None:
    import importlib

    try:
        # Any: distributed ships no type hints mypy --strict accepts.
        distributed: Any = importlib.import_module("distributed")
    except ImportError:  # pragma: no cover - a dependency of mapfocus
        raise MapFocusError("--dask needs dask.distributed: pip install "
                            "'dask[distributed]'") from None
    if address == "local":
        cluster: Any = distributed.LocalCluster(
            n_workers=n or os.cpu_count() or 1, threads_per_worker=1, processes=True,
            host="127.0.0.1", dashboard_address=None)
    else:
        cluster = None
    try:
        try:
            client = distributed.Client(cluster if cluster is not None else address, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise MapFocusError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
        with client:
            futures = {client.submit(run_task, task, pure=False): task for task in todo}
            try:
                for fut in distributed.as_completed(futures):
                    error = fut.exception()
                    record(futures[fut], None if error is not None else fut.result(), error)
            except BaseException:
                client.cancel(list(futures))
                raise
    finally:
        if cluster is not None:
            cluster.close()

