"""Turn a tree spec into a genuine py_trees tree, lean or stock.

>>> import py_trees
>>> from mapfocus.lang.treespec import Composite, Decorator, Leaf
>>> spec = Composite("GET-ITEM", "sequence", memory=True, children=(
...     Leaf("near?", "condition", "near"),
...     Decorator("3 tries", "retry", Leaf("catch", "action", "catch"), param=3)))
>>> def make_leaf(leaf: Leaf) -> py_trees.behaviour.Behaviour:
...     return py_trees.behaviours.Success(leaf.name)
>>> root = build_tree(spec, make_leaf=make_leaf, clock=lambda: 0.0)
>>> print(py_trees.display.ascii_tree(root), end="")
{-} GET-ITEM
    --> near?
    -^- 3 tries
        --> catch
>>> status_trace(root, 1)
['GET-ITEM:SUCCESS near?:SUCCESS 3 tries:SUCCESS catch:SUCCESS']

How each kind maps onto py_trees (the same for ``lean=False``, with
py_trees' own classes, and ``lean=True``, with :mod:`mapfocus.bt.lean`'s
subclasses of them):

=====================  ==============================================================
spec                   py_trees
=====================  ==============================================================
sequence / selector    ``composites.Sequence`` / ``Selector`` with ``memory``
parallel               ``composites.Parallel``: ``success_on_all`` is
                       ``ParallelPolicy.SuccessOnAll(synchronise)``; ``success_on_one``
                       is ``SuccessOnOne()``, which takes no ``synchronise``: it would
                       change nothing, since the first child SUCCESS ends the parallel
retry (attempts)       ``decorators.Retry(num_failures=attempts)``: FAILURE is RUNNING
                       until the ``attempts``-th failure
repeat (times)         ``decorators.Repeat(num_success=times)``
timeout (seconds)      :class:`~mapfocus.bt.clock.ClockTimeout` on the robot's ``clock``
one_shot               ``decorators.OneShot(policy=OneShotPolicy.ON_SUCCESSFUL_COMPLETION)``:
                       the child reruns after a FAILURE; after its first SUCCESS it is
                       never ticked again and the decorator returns SUCCESS
inverter, x_is_y       ``decorators.Inverter``, ``FailureIsSuccess``, ... ``RunningIsSuccess``
=====================  ==============================================================

A lean tree is fastest inside ``mapfocus.bt.lean.behaviour_tree(root)`` (a
:class:`mapfocus.bt.lean.BehaviourTree`, py_trees' class with a shorter
``tick()`` when nobody watches) or ticked by
``root.tick_once()``: then nothing watches the tick's yields and it runs as
compiled straight-line code (see :mod:`mapfocus.bt.lean`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from typing import Any

from py_trees import behaviour, common, composites, decorators

from mapfocus.bt import lean as bt_lean
from mapfocus.bt.clock import Clock, ClockTimeout
from mapfocus.lang.treespec import Composite, Decorator, Leaf, Node

__all__ = [
    "LEAN_CLASSES",
    "STOCK_CLASSES",
    "LeafFactory",
    "Maker",
    "build_tree",
    "count_ticks",
    "status_line",
    "status_trace",
    "walk",
]

LeafFactory = Callable[[Leaf], behaviour.Behaviour]
#: A py_trees class, called as ``cls(name, ...)``.
Maker = Callable[..., behaviour.Behaviour]

#: The py_trees classes each kind is built with, stock and lean.
STOCK_CLASSES: Mapping[str, Maker] = {
    "sequence": composites.Sequence, "selector": composites.Selector,
    "parallel": composites.Parallel,
    "inverter": decorators.Inverter, "retry": decorators.Retry, "repeat": decorators.Repeat,
    "timeout": ClockTimeout, "one_shot": decorators.OneShot,
    "failure_is_success": decorators.FailureIsSuccess,
    "failure_is_running": decorators.FailureIsRunning,
    "success_is_failure": decorators.SuccessIsFailure,
    "success_is_running": decorators.SuccessIsRunning,
    "running_is_failure": decorators.RunningIsFailure,
    "running_is_success": decorators.RunningIsSuccess,
}
LEAN_CLASSES: Mapping[str, Maker] = {
    "sequence": bt_lean.Sequence, "selector": bt_lean.Selector, "parallel": bt_lean.Parallel,
    "inverter": bt_lean.Inverter, "retry": bt_lean.Retry, "repeat": bt_lean.Repeat,
    "timeout": bt_lean.ClockTimeout, "one_shot": bt_lean.OneShot,
    "failure_is_success": bt_lean.FailureIsSuccess,
    "failure_is_running": bt_lean.FailureIsRunning,
    "success_is_failure": bt_lean.SuccessIsFailure,
    "success_is_running": bt_lean.SuccessIsRunning,
    "running_is_failure": bt_lean.RunningIsFailure,
    "running_is_success": bt_lean.RunningIsSuccess,
}


def build_tree(spec: Node, *, make_leaf: LeafFactory, clock: Clock,
               lean: bool = True) -> behaviour.Behaviour:
    """The py_trees tree of ``spec``; ``make_leaf`` builds each leaf (called
    once per leaf, in walk order), ``clock`` is the robot's time for timeouts.

    ``lean`` picks :mod:`mapfocus.bt.lean`'s classes (same semantics, cheaper
    ticks) or py_trees' stock ones; both trees tick identically.
    """
    classes = LEAN_CLASSES if lean else STOCK_CLASSES
    return _build(spec, make_leaf, clock, classes)


def _build(spec: Node, make_leaf: LeafFactory, clock: Clock,
           classes: Mapping[str, Maker]) -> behaviour.Behaviour:
    if isinstance(spec, Leaf):
        return make_leaf(spec)
    if isinstance(spec, Composite):
        children = [_build(c, make_leaf, clock, classes) for c in spec.children]
        return _composite(spec, children, classes[spec.kind])
    if isinstance(spec, Decorator):
        child = _build(spec.child, make_leaf, clock, classes)
        return classes[spec.kind](spec.name, child, **_decorator_args(spec, clock))
    raise TypeError(f"not a tree spec node: {spec!r}")


def _composite(spec: Composite, children: list[behaviour.Behaviour],
               cls: Maker) -> behaviour.Behaviour:
    if spec.kind == "parallel":
        policy: common.ParallelPolicy.Base = (
            common.ParallelPolicy.SuccessOnAll(synchronise=spec.synchronise)
            if spec.policy == "success_on_all" else common.ParallelPolicy.SuccessOnOne())
        return cls(spec.name, policy=policy, children=children)
    return cls(spec.name, memory=spec.memory, children=children)


def _decorator_args(spec: Decorator, clock: Clock) -> dict[str, Any]:
    """Keyword arguments of the py_trees constructor beyond ``name, child``."""
    if spec.kind in ("retry", "repeat", "timeout") and spec.param is None:
        raise ValueError(f"{spec.kind} decorator {spec.name!r} needs its parameter")
    if spec.kind == "retry":
        return {"num_failures": _count(spec)}
    if spec.kind == "repeat":
        return {"num_success": _count(spec)}
    if spec.kind == "timeout":
        seconds = float(spec.param or 0.0)
        if not seconds > 0:
            raise ValueError(f"timeout decorator {spec.name!r}: expected seconds > 0, "
                             f"got {spec.param!r}")
        return {"duration": seconds, "clock": clock}
    if spec.kind == "one_shot":
        return {"policy": common.OneShotPolicy.ON_SUCCESSFUL_COMPLETION}
    return {}


def _count(spec: Decorator) -> int:
    n = spec.param
    if not isinstance(n, int) or isinstance(n, bool) or n < 1:
        raise ValueError(f"{spec.kind} decorator {spec.name!r}: expected an integer >= 1, "
                         f"got {n!r}")
    return n


# -- traces ---------------------------------------------------------------------


def walk(root: behaviour.Behaviour) -> Iterator[behaviour.Behaviour]:
    """Every node, parent before children (the order of ``Node.walk``).

    >>> import py_trees
    >>> [n.name for n in walk(py_trees.composites.Sequence("s", True, [
    ...     py_trees.behaviours.Success("a"), py_trees.behaviours.Success("b")]))]
    ['s', 'a', 'b']
    """
    yield root
    for child in root.children:
        yield from walk(child)


def status_line(root: behaviour.Behaviour) -> str:
    """``name:STATUS`` of every node in walk order, space separated."""
    return " ".join(f"{n.name}:{n.status.name}" for n in walk(root))


def status_trace(root: behaviour.Behaviour, ticks: int,
                 before_tick: Callable[[int], None] | None = None, *,
                 tick: Callable[[], object] | None = None) -> list[str]:
    """Tick ``ticks`` times; per tick, :func:`status_line` after it.

    ``before_tick(i)`` runs before tick ``i`` (0-based), e.g. to advance a
    clock; ``tick`` defaults to ``root.tick_once`` (pass a
    ``BehaviourTree.tick`` to go through the tree custodian).
    """
    do_tick = root.tick_once if tick is None else tick
    lines = []
    for i in range(ticks):
        if before_tick is not None:
            before_tick(i)
        do_tick()
        lines.append(status_line(root))
    return lines


def count_ticks(root: behaviour.Behaviour, ticks: int,
                before_tick: Callable[[int], None] | None = None) -> list[int]:
    """How many behaviours each of ``ticks`` ticks reached (each ticked node
    yields itself once from ``root.tick()``).

    >>> import py_trees
    >>> sel = py_trees.composites.Selector("sel", False, [
    ...     py_trees.behaviours.Success("a"), py_trees.behaviours.Success("b")])
    >>> count_ticks(sel, 2)
    [2, 2]
    """
    counts = []
    for i in range(ticks):
        if before_tick is not None:
            before_tick(i)
        counts.append(sum(1 for _ in root.tick()))
    return counts
