"""Lean subclasses of py_trees' behaviours: the same tree, ticked for less.

Every class here subclasses the py_trees class of the same name
(``lean.Sequence`` is a :class:`py_trees.composites.Sequence`, ...), keeps
its attributes (``memory``, ``policy``, ``current_child``, ``decorated``,
``final_status``, counters...) and its observable semantics: statuses, the
order and number of ``initialise()``/``update()``/``terminate(new_status)``/
``stop()`` calls, priority interrupts, memory, ``tip()``, ``iterate()``,
feedback message texts, debug log lines, and the nodes the ``tick()``
generator yields (what visitors see, with the tree in the same state at each
yield). Lean and stock nodes mix freely in one tree, which renders with
:mod:`py_trees.display` and ticks inside :class:`py_trees.trees.BehaviourTree`.

>>> import py_trees
>>> Status = py_trees.common.Status
>>> guard = py_trees.behaviours.StatusQueue("guard?", [Status.SUCCESS],
...                                         eventually=Status.FAILURE)
>>> work = py_trees.behaviours.Running("work")         # stock leaves, lean composites
>>> root = Selector("root", memory=False, children=[
...     Inverter("not guard", guard), work])
>>> tree = behaviour_tree(root)                         # a py_trees BehaviourTree
>>> tree.tick(); print(py_trees.display.ascii_tree(root, show_status=True), end="")
[o] root [*]
    -^- not guard [x] -- success -> failure
        --> guard? [o]
    --> work [*] -- running
>>> tree.tick(); work.status    # guard FAILURE -> inverter SUCCESS preempts work
<Status.INVALID: 'INVALID'>

What the lean classes skip, and why nobody can tell:

* **Debug strings.** Stock py_trees formats a ``logger.debug`` f-string on
  every tick and stop (``f"{self.status}->{new_status}"`` formats two enums),
  discarded unless ``py_trees.logging.level`` is DEBUG. Lean nodes check the
  level when a tick starts; at DEBUG they run py_trees' own code, so the log
  is py_trees' to the letter (class names are the stock ones: ``Sequence``).
* **Empty hooks.** ``initialise()``/``terminate()`` are not called where the
  node's class has py_trees' empty defaults (calling them does nothing; a
  hook patched onto one *instance* rather than its class is therefore not
  seen). Hooks a class defines are always called, in py_trees' order.
* **Status validation by** ``list(common.Status)``, a list built per node
  per tick: an identity check on the enum class decides the same (falling
  back to py_trees' test for anything else).
* **Generator re-allocation.** Stock ``stop()`` stores a fresh ``tick()``
  generator in ``self.iterator``, which py_trees never uses; here
  ``iterator`` is a property creating it on first read. A generator runs no
  code until iterated, so creating it later is indistinguishable.
* **Feedback formatting.** Retry, Repeat, Timeout and the status-mapping
  decorators format a message every tick (Timeout a float). Lean nodes keep
  the message's parts and format them when ``feedback_message`` is read:
  same text, for whoever looks (display, visitors).
* **Generators when nobody watches.** ``tick_once()`` consumes ``tick()``
  without looking at the yields, so a lean node ticks its lean subtree with
  straight-line code instead (see *compiled ticks* below; other behaviours
  are still ticked through their generator and checked after every yield,
  as py_trees' composites do). Inside a BehaviourTree prepared by
  :func:`attach`, a tick with no non-full visitor is ticked the same way and
  yields nothing, and with no full visitor BehaviourTree.tick()'s own walk
  (``root.iterate()``) yields nothing: its loop bodies would have run no
  visitor. The visitors are read when the root starts its tick. The
  :class:`BehaviourTree` subclass goes one step further: with no visitor and
  no pre-tick handler of anyone else, its ``tick()`` makes neither generator
  and calls the root's compiled tick itself (handlers and ``count`` as in
  py_trees).
* **Nested generators in iterate()**: the same post-order walk with an
  explicit stack.

What is *not* skipped: a ``stop()`` that looks redundant still reaches user
hooks in py_trees (a Sequence starting afresh stops its finished children,
calling their ``terminate(INVALID)``; ``Decorator.stop(INVALID)`` forwards
to a child already INVALID). These calls are observable, so lean nodes make
them too, only cheaper. Nor is feedback left stale or skipped.

Compiled ticks: the first quiet tick of a lean composite or decorator
generates Python code for its subtree: one function per lean composite or
decorator, with the logic of :meth:`Sequence._tick_direct` and friends
unrolled over its children and lean leaves inlined; likewise one function
per lean composite or decorator that an interrupt may stop, unrolling the
``stop(INVALID)`` recursion through the subtree, and a parallel's verdict
(``_conclude``) with its stop. The code depends only on
the subtree's shape (a signature of its classes and child counts, taken by a
cheap walk), so all robots' trees of one shape share it: generated and
compiled once per shape (see :func:`compile_counts`), then bound to each
tree's nodes (a list passed to the shared functions), without generating
anything. Each function first checks that its node's children are still the
ones it was bound to (the same list, its length, each item by identity); if the
tree was edited (``add_child``, ``replace_child``, a new ``children``
list...), that node is ticked by the generic method instead and the code is
bound again, for the new shape, for the next tick.

Known differences: ``py_trees.utilities.get_fully_qualified_name`` (shown by
``dot_tree(..., with_qualified_names=True)``) names this module; ``tick()``
is a plain method returning a generator (``inspect.isgeneratorfunction``
says False); a composite's children list is read once per tick (py_trees
edits trees between ticks); if a pre-tick handler of an attached tree
raises, the next ``tick()`` of its root still counts as the tree's.
"""

from __future__ import annotations

import abc
import functools
import re
from collections.abc import Callable, Iterator
from typing import Any, ClassVar, TypeAlias, cast

from py_trees import behaviour, common, composites, decorators, trees
from py_trees import logging as pt_logging

from mapfocus.bt import clock as bt_clock
from mapfocus.bt.status import FAILURE, INVALID, RUNNING, SUCCESS

__all__ = [
    "BehaviourTree",
    "ClockTimeout",
    "FailureIsRunning",
    "FailureIsSuccess",
    "Feedback",
    "Inverter",
    "LeanBehaviour",
    "OneShot",
    "Parallel",
    "Repeat",
    "Retry",
    "RunningIsFailure",
    "RunningIsSuccess",
    "Selector",
    "Sequence",
    "Signature",
    "Status",
    "SuccessIsFailure",
    "SuccessIsRunning",
    "attach",
    "behaviour_tree",
    "compile_counts",
    "is_lean",
]

Status = common.Status
# Module constants: on Python 3.11 ``Status.SUCCESS`` (member access through
# the enum class) costs ten times a global.

_STATUSES = tuple(Status)
_INFO = pt_logging.Level.INFO
# What a composite reacts to after ticking a child ("node is child and ...").
_NOT_SUCCESS = (FAILURE, RUNNING, INVALID)  # a sequence stops at these
_SELECTED = (RUNNING, SUCCESS)  # a selector settles on these
_NOTHING: tuple[Status, ...] = ()  # parallels and decorators tick to the end

#: A feedback message, or the parts of one not yet formatted: ``(render, *args)``.
Feedback: TypeAlias = str | tuple[Any, ...]


def _debug() -> bool:
    """py_trees formats its debug messages only to drop them below DEBUG."""
    return pt_logging.level < _INFO


# -- feedback messages, formatted when read -------------------------------------


def _render(fb: Feedback) -> str:
    return fb if isinstance(fb, str) else str(fb[0](*fb[1:]))


def _feedback_of(node: behaviour.Behaviour) -> Feedback:
    """A node's message without formatting it (lean nodes keep the parts)."""
    fb: Feedback | None = getattr(node, "_fb", None)
    return node.feedback_message if fb is None else fb


def _counted(head: str, count: int, total: int, noun: str) -> str:
    return f"{head} [status: {count} {noun} from {total}]"


def _suffixed(head: str, child: Feedback) -> str:
    text = _render(child)
    return head + (f" [{text}]" if text else "")


def _bracketed(head: str, child: Feedback) -> str:
    return f"{head} [{_render(child)}]"


def _remaining(seconds: float) -> str:
    return f"time still ticking ... [remaining: {seconds}s]"


def _wrap(head: str, child: Feedback) -> Feedback:
    """``head + " [child msg]"``, or ``head`` alone for an empty child message."""
    if isinstance(child, str) and not child:
        return head
    return (_suffixed, head, child)


# -- ticking children nobody watches ----------------------------------------------


def _tick_quietly(child: behaviour.Behaviour, react_on: tuple[Status, ...]) -> bool:
    """Tick ``child`` with nobody watching the yields; True if its parent must
    react (stock: ``node is child and node.status in react_on`` after a yield).

    Lean children tick directly. Other behaviours are ticked through their
    generator and checked after every yield, as py_trees' composites do, so
    a child yielding itself early is handled the same.
    """
    direct = getattr(child.__class__, "_direct", None)
    if direct is not None:
        direct(child)
        return child.status in react_on
    return any(node is child and node.status in react_on for node in child.tick())


#: Methods whose lean versions make a class's tick compilable (see _LeanNode._lean_shape).
_MACHINERY = ("tick", "tick_once", "stop", "_tick_gen", "_tick_direct", "_settle", "_enter",
              "_halt", "_select", "_fail", "_conclude")


class _Lean:
    """Marks lean nodes (a plain class: isinstance() on it is fast, unlike ABCs)."""

    __slots__ = ()


class _LeanNode(_Lean, behaviour.Behaviour):
    """What all lean classes share: tick dispatch, lazy iterator and messages."""

    # What a tick reads and writes lives in slots, inside the node object:
    # in an instance's attribute values (a separate allocation) it would cost
    # more cache misses when thousands of trees tick in turn. Slots nobody
    # set read as missing attributes, as on py_trees' classes (``memory`` of
    # a decorator).
    __slots__ = (
        "_bt",
        "_fb",
        "_iterator",
        "_plan",
        "_skip_iterate",
        "children",
        "current_child",
        "decorated",
        "memory",
        "policy",
        "status",
    )
    # Pending tick from an attached BehaviourTree (set by its pre-tick handler).
    _bt: trees.BehaviourTree | None
    _skip_iterate: bool
    _iterator: Iterator[behaviour.Behaviour] | None
    _fb: Feedback
    _plan: _Plan | None
    #: The direct tick, or None when a subclass overrides tick().
    _direct: ClassVar[Callable[[Any], None] | None] = None
    #: Whether iterate() may walk this node's children inline.
    _lean_iterate: ClassVar[bool] = True
    #: Whether initialise()/terminate() are more than py_trees' empty defaults.
    _calls_init: ClassVar[bool] = True
    _calls_term: ClassVar[bool] = True
    #: "leaf", "sequence", ... if the compiler may unroll this class; set with
    #: _shape_of, the class whose machinery the shape stands for.
    _lean_shape: ClassVar[str | None] = None
    _shape_of: ClassVar[type | None] = None

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self._bt, self._skip_iterate, self._iterator, self._fb, self._plan = (
            None, False, None, "", None)
        super().__init__(*args, **kwargs)

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        # A user's own tick() must be driven through its generator.
        cls._direct = cls._tick_direct if cls.tick is _LeanNode.tick else None
        cls._lean_iterate = cls.iterate is _LeanNode.iterate
        cls._calls_init = cls.initialise is not behaviour.Behaviour.initialise
        cls._calls_term = cls.terminate is not behaviour.Behaviour.terminate
        if "_lean_shape" in cls.__dict__:
            cls._shape_of = cls
        elif cls._shape_of is not None and any(
                getattr(cls, m, None) is not getattr(cls._shape_of, m, None) for m in _MACHINERY):
            cls._lean_shape = None  # its own tick machinery: not compilable

    # -- the two ways to tick: watched (a generator) and direct --------------

    @abc.abstractmethod
    def _tick_gen(self) -> Iterator[behaviour.Behaviour]:
        """py_trees' tick generator: the same yields, less work between."""

    @abc.abstractmethod
    def _tick_direct(self) -> None:
        """The same tick for nobody watching: no generators, no yields."""

    def _run_direct(self) -> None:
        """Tick directly, through compiled code where there is some."""
        self._tick_direct()

    def tick(self) -> Iterator[behaviour.Behaviour]:
        """Tick the behaviour (a generator, as py_trees' ``tick()``)."""
        bt = self._bt
        if bt is not None:
            self._bt = None
            return self._tick_for_tree(bt)
        return self._fresh_tick()

    def _fresh_tick(self) -> Iterator[behaviour.Behaviour]:
        if _debug():  # py_trees' own code, so the log is py_trees'
            return super().tick()
        return self._tick_gen()

    def tick_once(self) -> None:
        """Tick without generators when nothing could tell the difference."""
        if self._direct is None or self._bt is not None or _debug():
            for _ in self.tick():
                pass
        else:
            self._run_direct()

    def _tick_for_tree(self, bt: trees.BehaviourTree) -> Iterator[behaviour.Behaviour]:
        """The tick BehaviourTree.tick() asked for: yields only if a visitor looks."""
        if pt_logging.level < _INFO or self._direct is None:
            return self._fresh_tick()
        if not bt.visitors:  # the usual case, on the hot path
            return self._quiet_tick(self._lean_iterate)
        watched = full = False
        for visitor in bt.visitors:
            if visitor.full:
                full = True
            else:
                watched = True
        skip_iterate = not full and self._lean_iterate
        if watched:
            return self._watched_tick(skip_iterate)
        return self._quiet_tick(skip_iterate)

    def _watched_tick(self, skip_iterate: bool) -> Iterator[behaviour.Behaviour]:
        yield from self._tick_gen()
        self._skip_iterate = skip_iterate

    def _quiet_tick(self, skip_iterate: bool) -> Iterator[behaviour.Behaviour]:
        self._run_direct()
        self._skip_iterate = skip_iterate
        yield from ()

    def _settle(self) -> None:
        """The end of Behaviour.tick(): update(), validate, stop if finished."""
        new_status = self.update()
        if new_status.__class__ is not Status:
            new_status = self._checked(new_status)
        if new_status is not RUNNING:
            self.stop(new_status)
        self.status = new_status

    def _checked(self, new_status: Any) -> Status:
        """py_trees' check of what update() returned (``in list(Status)``)."""
        if new_status in _STATUSES:
            return new_status  # type: ignore[no-any-return]
        self.logger.error("A behaviour returned an invalid status, setting to INVALID "
                          f"[{new_status}][{self.name}]")
        return INVALID

    # -- introspection ---------------------------------------------------------

    def iterate(self, direct_descendants: bool = False) -> Iterator[behaviour.Behaviour]:
        """py_trees' post-order walk (children's subtrees, then self)."""
        if self._skip_iterate:  # BehaviourTree.tick()'s own walk, with no visitor
            self._skip_iterate = False
            return iter(())
        if direct_descendants:
            return self._iterate_children()
        return self._iterate_all()

    def _iterate_children(self) -> Iterator[behaviour.Behaviour]:
        yield from self.children
        yield self

    def _iterate_all(self) -> Iterator[behaviour.Behaviour]:
        # One frame instead of one generator per level; live list iterators,
        # as py_trees' nested ``for child in self.children`` loops.
        stack: list[tuple[behaviour.Behaviour, Iterator[behaviour.Behaviour]]] = [
            (self, iter(self.children))]
        while stack:
            node, children = stack[-1]
            for child in children:
                if getattr(child.__class__, "_lean_iterate", False):
                    stack.append((child, iter(child.children)))
                    break
                yield from child.iterate()
            else:
                stack.pop()
                yield node

    @property
    def iterator(self) -> Iterator[behaviour.Behaviour]:
        """py_trees' ``iterator`` attribute, created when first read."""
        if self._iterator is None:
            self._iterator = self._fresh_tick()
        return self._iterator

    @iterator.setter
    def iterator(self, value: Iterator[behaviour.Behaviour]) -> None:
        self._iterator = value

    @property
    def feedback_message(self) -> str:
        """py_trees' ``feedback_message``, formatted when read."""
        return _render(self._fb)

    @feedback_message.setter
    def feedback_message(self, value: str) -> None:
        self._fb = value


class LeanBehaviour(_LeanNode):
    """Base for leaves: a :class:`py_trees.behaviour.Behaviour` ticking for less.

    Write ``initialise``/``update``/``terminate`` as for py_trees (and return
    module-level constants rather than ``Status.X``: cheaper on Python 3.11):

    >>> SUCCESS = Status.SUCCESS
    >>> class Ping(LeanBehaviour):
    ...     def update(self) -> Status:
    ...         self.feedback_message = "pong"
    ...         return SUCCESS
    >>> ping = Ping("ping"); ping.tick_once(); ping.status, ping.feedback_message
    (<Status.SUCCESS: 'SUCCESS'>, 'pong')
    """

    _lean_shape = "leaf"

    def _tick_gen(self) -> Iterator[behaviour.Behaviour]:
        self._tick_direct()  # Behaviour.tick yields nothing before its end
        yield self

    def _tick_direct(self) -> None:
        if self.status is not RUNNING and self._calls_init:
            self.initialise()
        self._settle()

    def stop(self, new_status: Status) -> None:
        """terminate(new_status), then take the status (py_trees' Behaviour.stop)."""
        if pt_logging.level < _INFO:
            behaviour.Behaviour.stop(self, new_status)
            return
        if self._calls_term:
            self.terminate(new_status)
        self.status = new_status
        self._iterator = None


class _LeanInternal(_LeanNode):
    """Composites and decorators: their quiet ticks are compiled."""

    def _run_direct(self) -> None:
        plan = self._plan
        if plan is None or not plan.valid:
            plan = self._plan = _compile(self)
        plan.tick()


# -- composites -----------------------------------------------------------------


class _LeanComposite(_LeanInternal, composites.Composite):
    def stop(self, new_status: Status = INVALID) -> None:
        """py_trees' Composite.stop: an interrupt (INVALID) stops live children."""
        if pt_logging.level < _INFO:
            super().stop(new_status)  # the stock class's stop, with its log line
            return
        if new_status is INVALID:
            self.current_child = None
            for child in self.children:
                if child.status is not INVALID:
                    child.stop(new_status)
        if self._calls_term:
            self.terminate(new_status)
        self.status = new_status
        self._iterator = None


class Sequence(_LeanComposite, composites.Sequence):
    """py_trees' Sequence: children in turn while they succeed.

    >>> import py_trees
    >>> seq = Sequence("seq", memory=True, children=[
    ...     py_trees.behaviours.Success("a"), py_trees.behaviours.Running("b")])
    >>> seq.tick_once(); seq.status, seq.current_child.name
    (<Status.RUNNING: 'RUNNING'>, 'b')
    """

    _lean_shape = "sequence"

    def _enter(self) -> int:
        """Stock preamble: the index to start from, -1 if there is no child."""
        children = self.children
        index = 0
        if self.status is not RUNNING:
            self.current_child = children[0] if children else None
            for child in children:
                if child.status is not INVALID:
                    child.stop(INVALID)
            if self._calls_init:
                self.initialise()
        elif self.memory and self.current_child is not None:
            index = children.index(self.current_child)
        else:
            self.current_child = children[0] if children else None
        if not children:
            self.current_child = None
            self.stop(SUCCESS)
            return -1
        return index

    def _halt(self, index: int, status: Status) -> None:
        """The child at ``index`` ended the run with RUNNING/FAILURE/INVALID."""
        if not self.memory:  # kill dangling runners after it
            children = self.children
            for i in range(index + 1, len(children)):
                if children[i].status is not INVALID:
                    children[i].stop(INVALID)
        if status is not RUNNING:
            self.stop(status)
        else:
            self.status = status

    def _tick_gen(self) -> Iterator[behaviour.Behaviour]:
        index = self._enter()
        if index >= 0:
            children = self.children
            n = len(children)
            while index < n:
                child = children[index]
                for node in child.tick():
                    yield node
                    if node is child and node.status is not SUCCESS:
                        self._halt(index, node.status)
                        yield self
                        return
                index += 1
                if index < n:
                    self.current_child = children[index]
            self.stop(SUCCESS)
        yield self

    def _tick_direct(self) -> None:
        index = self._enter()
        if index < 0:
            return
        children = self.children
        n = len(children)
        while index < n:
            child = children[index]
            if _tick_quietly(child, _NOT_SUCCESS):
                self._halt(index, child.status)
                return
            index += 1
            if index < n:
                self.current_child = children[index]
        self.stop(SUCCESS)


class Selector(_LeanComposite, composites.Selector):
    """py_trees' Selector: the first child (in priority order) not failing.

    A higher-priority child turning RUNNING/SUCCESS preempts a lower one that
    was RUNNING: the latter is stopped with INVALID.
    """

    _lean_shape = "selector"

    def _enter(self) -> int:
        """Stock preamble: the index to start from, -1 if there is no child."""
        children = self.children
        if self.status is not RUNNING:
            self.current_child = children[0] if children else None
            if self._calls_init:
                self.initialise()
        if not children:
            self.current_child = None
            self.stop(FAILURE)
            return -1
        if not self.memory:
            return 0
        assert self.current_child is not None  # as py_trees: set whenever children exist
        index = children.index(self.current_child)
        for i in range(index):  # py_trees clears them, for display's sake
            if children[i].status is not INVALID:
                children[i].stop(INVALID)
        return index

    def _select(self, child: behaviour.Behaviour, previous: behaviour.Behaviour | None) -> None:
        """``child`` is RUNNING or SUCCESS: it is the selector's choice."""
        self.current_child = child
        if previous is None or previous is not child:
            passed = False  # a new choice: invalidate every lower priority
            for other in self.children:
                if passed and other.status is not INVALID:
                    other.stop(INVALID)
                passed = passed or other is child
        if child.status is SUCCESS:
            self.stop(SUCCESS)
        else:
            self.status = child.status

    def _fail(self) -> None:
        self.stop(FAILURE)
        self.current_child = self.children[-1] if self.children else None

    def _tick_gen(self) -> Iterator[behaviour.Behaviour]:
        index = self._enter()
        if index >= 0:
            previous = self.current_child
            children = self.children
            n = len(children)
            while index < n:
                child = children[index]
                for node in child.tick():
                    yield node
                    if node is child and (node.status is RUNNING or node.status is SUCCESS):
                        self._select(child, previous)
                        yield self
                        return
                index += 1
            self._fail()
        yield self

    def _tick_direct(self) -> None:
        index = self._enter()
        if index < 0:
            return
        previous = self.current_child
        children = self.children
        n = len(children)
        while index < n:
            child = children[index]
            if _tick_quietly(child, _SELECTED):
                self._select(child, previous)
                return
            index += 1
        self._fail()


class Parallel(_LeanComposite, composites.Parallel):
    """py_trees' Parallel: every child each tick, the policy decides.

    >>> import py_trees
    >>> par = Parallel("par", policy=py_trees.common.ParallelPolicy.SuccessOnOne(),
    ...                children=[py_trees.behaviours.Running("a"),
    ...                          py_trees.behaviours.Success("b")])
    >>> par.tick_once(); par.status, [c.status.name for c in par.children]
    (<Status.SUCCESS: 'SUCCESS'>, ['INVALID', 'SUCCESS'])
    """

    _lean_shape = "parallel"

    def _enter(self) -> bool:
        """Stock preamble: False if there is no child (then already stopped)."""
        self.validate_policy_configuration()
        if self.status is not RUNNING:
            for child in self.children:  # old SUCCESS flags would break synchronise
                if child.status is not INVALID:
                    child.stop(INVALID)
            self.current_child = None
            if self._calls_init:
                self.initialise()
        if not self.children:
            self.current_child = None
            self.stop(SUCCESS)
            return False
        return True

    def _conclude(self) -> None:
        """Stock's verdict over the children's statuses."""
        children = self.children
        self.current_child = children[-1]
        for child in children:
            if child.status is FAILURE:
                self.current_child = child
                new_status = FAILURE
                break
        else:
            new_status = self._policy_verdict(children)
        if new_status is not RUNNING:
            self.stop(new_status)
        self.status = new_status

    def _policy_verdict(self, children: list[behaviour.Behaviour]) -> Status:
        policy = self.policy
        if isinstance(policy, common.ParallelPolicy.SuccessOnAll):
            for child in children:
                if child.status is not SUCCESS:
                    return RUNNING
            self.current_child = children[-1]
            return SUCCESS
        if isinstance(policy, common.ParallelPolicy.SuccessOnOne):
            for child in reversed(children):
                if child.status is SUCCESS:
                    self.current_child = child
                    return SUCCESS
            return RUNNING
        if isinstance(policy, common.ParallelPolicy.SuccessOnSelected):
            if all(c.status is SUCCESS for c in policy.children):
                self.current_child = policy.children[-1]
                return SUCCESS
            return RUNNING
        raise RuntimeError("this parallel has been configured with an unrecognised policy "
                           f"[{type(policy)}]")

    def _tick_gen(self) -> Iterator[behaviour.Behaviour]:
        if self._enter():
            for child in self.children:
                if self.policy.synchronise and child.status is SUCCESS:
                    continue
                yield from child.tick()
            self._conclude()
        yield self

    def _tick_direct(self) -> None:
        if not self._enter():
            return
        synchronise = self.policy.synchronise
        for child in self.children:
            if synchronise and child.status is SUCCESS:
                continue
            _tick_quietly(child, _NOTHING)
        self._conclude()

    def stop(self, new_status: Status = INVALID) -> None:
        """py_trees' Parallel.stop: RUNNING children are stopped with INVALID."""
        if pt_logging.level < _INFO:
            composites.Parallel.stop(self, new_status)
            return
        for child in self.children:
            if child.status is RUNNING:
                child.stop(INVALID)
        _LeanComposite.stop(self, new_status)


# -- decorators -----------------------------------------------------------------


class _LeanDecorator(_LeanInternal, decorators.Decorator):
    _lean_shape = "decorator"

    def _tick_gen(self) -> Iterator[behaviour.Behaviour]:
        if self.status is not RUNNING and self._calls_init:
            self.initialise()
        yield from self.decorated.tick()
        self._settle()
        yield self

    def _tick_direct(self) -> None:
        if self.status is not RUNNING and self._calls_init:
            self.initialise()
        _tick_quietly(self.decorated, _NOTHING)
        self._settle()

    def stop(self, new_status: Status) -> None:
        """py_trees' Decorator.stop: a dangling (RUNNING) child is stopped too."""
        if pt_logging.level < _INFO:
            decorators.Decorator.stop(self, new_status)
            return
        if self._calls_term:
            self.terminate(new_status)
        decorated = self.decorated
        if new_status is INVALID:  # reaches the child's terminate(), even if INVALID
            decorated.stop(new_status)
        if decorated.status is RUNNING:
            decorated.stop(INVALID)
        self.status = new_status


class Inverter(_LeanDecorator, decorators.Inverter):
    """py_trees' Inverter: SUCCESS <-> FAILURE."""

    def update(self) -> Status:
        status = self.decorated.status
        if status is SUCCESS:
            self._fb = "success -> failure"
            return FAILURE
        if status is FAILURE:
            self._fb = "failure -> success"
            return SUCCESS
        self._fb = _feedback_of(self.decorated)
        return status


class _Mapping(_LeanDecorator):
    """Map one child status to another, as py_trees' X-is-Y decorators."""

    _from: ClassVar[Status]
    _to: ClassVar[Status]
    _head: ClassVar[str]

    def update(self) -> Status:
        status = self.decorated.status
        child_fb = _feedback_of(self.decorated)
        if status is self._from:
            self._fb = _wrap(self._head, child_fb)
            return self._to
        self._fb = child_fb
        return status


class FailureIsSuccess(_Mapping, decorators.FailureIsSuccess):
    """py_trees' FailureIsSuccess."""

    _from, _to, _head = FAILURE, SUCCESS, "failure is success"


class FailureIsRunning(_Mapping, decorators.FailureIsRunning):
    """py_trees' FailureIsRunning."""

    _from, _to, _head = FAILURE, RUNNING, "failure is running"


class SuccessIsFailure(_Mapping, decorators.SuccessIsFailure):
    """py_trees' SuccessIsFailure."""

    _from, _to, _head = SUCCESS, FAILURE, "success is failure"


class RunningIsFailure(_Mapping, decorators.RunningIsFailure):
    """py_trees' RunningIsFailure (the RUNNING child is then stopped)."""

    _from, _to, _head = RUNNING, FAILURE, "running is failure"


class RunningIsSuccess(_Mapping, decorators.RunningIsSuccess):
    """py_trees' RunningIsSuccess (the RUNNING child is then stopped)."""

    _from, _to, _head = RUNNING, SUCCESS, "running is success"


class SuccessIsRunning(_Mapping, decorators.SuccessIsRunning):
    """py_trees' SuccessIsRunning (its message keeps the brackets when empty)."""

    _from, _to, _head = SUCCESS, RUNNING, "success is running"

    def update(self) -> Status:
        status = self.decorated.status
        child_fb = _feedback_of(self.decorated)
        if status is SUCCESS:
            self._fb = (_bracketed, self._head, child_fb)
            return RUNNING
        self._fb = child_fb
        return status


class Retry(_LeanDecorator, decorators.Retry):
    """py_trees' Retry: FAILURE is RUNNING until ``num_failures`` failures."""

    def update(self) -> Status:
        status = self.decorated.status
        if status is FAILURE:
            self.failures += 1
            if self.failures < self.num_failures:
                self._fb = (_counted, "attempt failed", self.failures, self.num_failures, "failure")
                return RUNNING
            self._fb = (_counted, "final failure", self.failures, self.num_failures, "failure")
            return FAILURE
        if status is RUNNING:
            self._fb = (_counted, "running", self.failures, self.num_failures, "failure")
            return RUNNING
        self._fb = (_counted, "succeeded", self.failures, self.num_failures, "failure")
        return SUCCESS


class Repeat(_LeanDecorator, decorators.Repeat):
    """py_trees' Repeat: SUCCESS is RUNNING until ``num_success`` successes."""

    def update(self) -> Status:
        status = self.decorated.status
        if status is FAILURE:
            self._fb = (_counted, "failed, aborting", self.success, self.num_success, "success")
            return FAILURE
        if status is SUCCESS:
            self.success += 1
            self._fb = (_counted, "success", self.success, self.num_success, "success")
            return SUCCESS if self.success == self.num_success else RUNNING
        self._fb = (_counted, "running", self.success, self.num_success, "success")
        return RUNNING


class OneShot(_LeanDecorator, decorators.OneShot):
    """py_trees' OneShot: once the policy's completion is reached, the child is
    never ticked again and the decorator returns that status."""

    _lean_shape = "oneshot"

    def _tick_gen(self) -> Iterator[behaviour.Behaviour]:
        if self.final_status:  # bounce: tick as a plain behaviour
            self._bounce()
            yield self
        else:
            yield from _LeanDecorator._tick_gen(self)

    def _tick_direct(self) -> None:
        if self.final_status:
            self._bounce()
        else:
            _LeanDecorator._tick_direct(self)

    def _bounce(self) -> None:
        if self.status is not RUNNING and self._calls_init:
            self.initialise()
        self._settle()

    def update(self) -> Status:
        if self.final_status:
            if _debug():
                self.logger.debug(f"{self.__class__.__name__}.update()[bouncing]")
            return self.final_status
        return self.decorated.status

    def terminate(self, new_status: Status) -> None:
        if not self.final_status and new_status in self.policy.value:
            if _debug():
                self.logger.debug(f"{self.__class__.__name__}.terminate({new_status})"
                                  "[oneshot completed]")
            self._fb = "oneshot completed"
            self.final_status = new_status
        elif _debug():
            self.logger.debug(f"{self.__class__.__name__}.terminate({new_status})")


class ClockTimeout(_LeanDecorator, bt_clock.ClockTimeout):
    """:class:`mapfocus.bt.clock.ClockTimeout`, lean: FAILURE once the robot's
    clock passes the deadline while the child still runs."""

    def initialise(self) -> None:
        self.finish_time = self.clock() + self.duration
        self._fb = ""

    def update(self) -> Status:
        current_time = self.clock()
        decorated = self.decorated
        if decorated.status is RUNNING and current_time > self.finish_time:
            self._fb = "timed out"
            if _debug():
                self.logger.debug(f"{self.__class__.__name__}.update() timed out")
            decorated.stop(INVALID)
            return FAILURE
        if decorated.status is RUNNING:
            self._fb = (_remaining, self.finish_time - current_time)
        else:
            self._fb = "child finished before timeout triggered"
        return decorated.status


# -- compiled quiet ticks ---------------------------------------------------------
#
# The generic _tick_direct methods above loop over children, dispatch on their
# classes and call small helpers; for a 30-node tree that is most of the tick.
# _Compiler unrolls them for one subtree: the generated code does what those
# methods do, in the same order, with the structure (which child is where, and
# of which class) fixed when compiled and checked on entry to each function.


class _Plan:
    """A compiled quiet tick of one subtree; invalid once its structure changed."""

    __slots__ = ("tick", "valid")

    def __init__(self) -> None:
        self.tick: Callable[[], None] = _nothing
        self.valid = True


def _nothing() -> None:
    pass


def _fallback(w: list[Any], node: _LeanNode) -> None:
    """A compiled function's node was edited: tick it generically, recompile."""
    w[0].valid = False
    node.__class__._tick_direct(node)


#: What generated code may name, besides the nodes and lists passed in.
_GENERATED_GLOBALS = {"RUNNING": RUNNING, "SUCCESS": SUCCESS, "FAILURE": FAILURE,
                      "INVALID": INVALID, "Status": Status, "_tick_quietly": _tick_quietly,
                      "_NOT_SUCCESS": _NOT_SUCCESS, "_SELECTED": _SELECTED,
                      "_NOTHING": _NOTHING, "_pt_logging": pt_logging, "_INFO": _INFO,
                      "_SuccessOnSelected": common.ParallelPolicy.SuccessOnSelected,
                      "_partial": functools.partial, "_fallback": _fallback}
# The generated source is one function per composite or decorator and a
# factory, ``_bind(plan, nodes)``, which lists one tree's plan, nodes and
# children lists (``W``) and returns the entry ``f0`` bound to it. The code
# objects and functions are shared by all trees of one shape (compiled once,
# hot in the caches when thousands of trees tick); a tree is one list, and a
# tick touches the nodes it reads, not the whole tree. (Closures, a function
# and a cell per name and tree, measured 1.2x slower at 100 robots.)
_REFERENCE = re.compile(r"\b[nl]\d+\b")
_REACTION = {"_NOT_SUCCESS": "s is not SUCCESS", "_SELECTED": "s is RUNNING or s is SUCCESS",
             "_NOTHING": "False"}
_CALL = re.compile(r"\b([fg]\d+)\(\)")
_ENTRIES: dict[str, Callable[..., Callable[[], None]]] = {}
_MAX_ENTRIES = 512


def _indent(lines: list[str]) -> list[str]:
    return ["    " + line for line in lines]


def _patched(n: str, method: str) -> str:
    """Generated test: is ``method`` of node ``n`` not its class's (patched onto
    the instance)? Not ``"stop" in n.__dict__``: on Python 3.11 reading an
    object's ``__dict__`` turns its inline attribute values into a real dict,
    which slows every later attribute access of that node."""
    return f'getattr({n}.{method}, "__func__", None) is not {n}.__class__.{method}'


def _decorated(node: behaviour.Behaviour) -> behaviour.Behaviour:
    return cast(decorators.Decorator, node).decorated


class _Compiler:
    """Generates the source of one subtree's quiet tick.

    >>> import py_trees
    >>> tree = Inverter("not", py_trees.behaviours.Success("ok"))
    >>> print(_Compiler(tree).source(), end="")  # doctest: +ELLIPSIS
    def f0(W):
        n0 = W[1]
        n1 = W[2]
        if n0.decorated is not n1:
            return _fallback(W, n0)
        hit = _tick_quietly(n1, _NOTHING)
        s = n1.status
        s = n0.update()
    ...
    def _bind(_plan, _w):
        return _partial(f0, [_plan, _w[0], _w[1]])
    """

    def __init__(self, root: behaviour.Behaviour) -> None:
        self.nodes: list[behaviour.Behaviour] = []
        self.names: dict[int, str] = {}
        self.defs: list[str] = []
        self.calls: dict[int, str] = {}
        self.stop_calls: dict[int, str] = {}
        self.entry = self.function(root)

    # -- what a node is, for the generated code ------------------------------------

    def name(self, node: behaviour.Behaviour) -> str:
        key = id(node)
        if key not in self.names:
            self.names[key] = f"n{len(self.nodes)}"
            self.nodes.append(node)
        return self.names[key]

    @staticmethod
    def shape(node: behaviour.Behaviour) -> str | None:
        """The node's unrollable shape, None to tick it through _tick_quietly."""
        if not isinstance(node, _Lean):
            return None
        shape: str | None = getattr(node.__class__, "_lean_shape", None)
        if shape in ("sequence", "selector", "parallel") and not node.children:
            return None  # rare and trivial: the generic method will do
        return shape

    @staticmethod
    def flag(node: behaviour.Behaviour, hook: str) -> bool:
        return bool(getattr(node.__class__, hook))

    # -- fragments -------------------------------------------------------------------

    def stop_invalid(self, node: behaviour.Behaviour) -> list[str]:
        """``if not INVALID: node.stop(INVALID)``, unrolled for lean nodes."""
        return [f"if {self.name(node)}.status is not INVALID:",
                *_indent(self.stopped_invalid(node))]

    def stopped_invalid(self, node: behaviour.Behaviour) -> list[str]:
        """``node.stop(INVALID)``: inlined for lean leaves, a generated function
        for lean composites and decorators, the method for anything else."""
        n = self.name(node)
        shape = self.shape(node)
        if shape == "leaf":
            term = [f"{n}.terminate(INVALID)"] if self.flag(node, "_calls_term") else []
            return [*term, f"{n}.status = INVALID", f"{n}._iterator = None"]
        if shape is None:
            return [f"{n}.stop(INVALID)"]
        return [self.stopper(node)]

    def stopper(self, node: behaviour.Behaviour) -> str:
        """Generate the function stopping ``node`` with INVALID; return the call to it.

        An interrupt stops a whole subtree: ``_LeanComposite.stop``,
        ``Parallel.stop`` and ``_LeanDecorator.stop`` recursing through its
        lean nodes, unrolled here in the same order (a decorator forwards the
        stop to its child even when the child is INVALID). Each function
        checks, as the tick functions do, that its node's children are still
        the ones it was generated for, and hands over to the node's own
        ``stop()`` otherwise, at DEBUG (for py_trees' log lines) and when a
        ``stop`` was patched onto the node itself (a test counting stops).
        """
        key = id(node)
        if key not in self.stop_calls:
            n = self.name(node)
            self.stop_calls[key] = f"g{n[1:]}()"
            lines = [f"if _pt_logging.level < _INFO or {_patched(n, 'stop')}:",
                     f"    return {n}.stop(INVALID)"]
            term = [f"{n}.terminate(INVALID)"] if self.flag(node, "_calls_term") else []
            if self.shape(node) in ("decorator", "oneshot"):
                child = _decorated(node)
                c = self.name(child)
                lines += [f"if {n}.decorated is not {c}:", f"    return {n}.stop(INVALID)",
                          *term, *self.stopped_invalid(child)]
                if self.shape(child) is None:  # a lean child is INVALID by now
                    lines += [f"if {c}.status is RUNNING:", *_indent(self.stopped_invalid(child))]
                lines.append(f"{n}.status = INVALID")
            else:
                kids = node.children
                lines += self.children_checked(node, f"{n}.stop(INVALID)")
                if self.shape(node) == "parallel":
                    for kid in kids:
                        lines += [f"if {self.name(kid)}.status is RUNNING:",
                                  *_indent(self.stopped_invalid(kid))]
                lines.append(f"{n}.current_child = None")
                for kid in kids:
                    lines += self.stop_invalid(kid)
                lines += [*term, f"{n}.status = INVALID", f"{n}._iterator = None"]
            self.defs.append("\n".join([f"def g{n[1:]}():", *_indent(lines)]))
        return self.stop_calls[key]

    def tick_child(self, node: behaviour.Behaviour, react: str) -> tuple[list[str], str]:
        """Lines ticking ``node`` (its status then in ``s``), and the condition
        on which the parent reacts."""
        n = self.name(node)
        shape = self.shape(node)
        if shape == "leaf":  # LeanBehaviour._tick_direct and .stop, inlined
            init = ([f"if {n}.status is not RUNNING:", f"    {n}.initialise()"]
                    if self.flag(node, "_calls_init") else [])
            term = [f"{n}.terminate(s)"] if self.flag(node, "_calls_term") else []
            return [*init, f"s = {n}.update()", "if s.__class__ is not Status:",
                    f"    s = {n}._checked(s)", "if s is not RUNNING:",
                    *_indent([*term, f"{n}._iterator = None"]), f"{n}.status = s"
                    ], _REACTION[react]
        if shape is not None:
            return [self.function(node), f"s = {n}.status"], _REACTION[react]
        return [f"hit = _tick_quietly({n}, {react})", f"s = {n}.status"], "hit"

    def stopped(self, node: behaviour.Behaviour, status: str) -> list[str]:
        """_LeanComposite.stop(status) for a status other than INVALID."""
        n = self.name(node)
        term = [f"{n}.terminate({status})"] if self.flag(node, "_calls_term") else []
        return [*term, f"{n}.status = {status}", f"{n}._iterator = None"]

    def initialised(self, node: behaviour.Behaviour) -> list[str]:
        return [f"{self.name(node)}.initialise()"] if self.flag(node, "_calls_init") else []

    def children_checked(self, node: behaviour.Behaviour, otherwise: str | None = None
                         ) -> list[str]:
        """Return ``otherwise`` (default: the generic tick) if the children changed."""
        # The list is compared, item by item, by identity with the children
        # the code was generated for (a copy of the list to compare with
        # would cost one more object, and cache line, per composite and tick).
        n = self.name(node)
        lst = f"l{n[1:]}"
        same = [f"len({lst}) != {len(node.children)}"] + [
            f"{lst}[{i}] is not {self.name(kid)}" for i, kid in enumerate(node.children)]
        return [f"if {n}.children is not {lst} or {' or '.join(same)}:",
                f"    return {otherwise or f'_fallback({n})'}"]

    # -- one function per composite/decorator -------------------------------------------

    def function(self, node: behaviour.Behaviour) -> str:
        """Generate the function ticking ``node``; return the call to it."""
        key = id(node)
        if key not in self.calls:
            fname = f"f{self.name(node)[1:]}"
            self.calls[key] = f"{fname}()"
            body = getattr(self, f"_{self.shape(node)}")(node)
            self.defs.append("\n".join([f"def {fname}():", *_indent(body)]))
        return self.calls[key]

    def _sequence(self, node: behaviour.Behaviour) -> list[str]:
        n, kids = self.name(node), node.children
        k = [self.name(c) for c in kids]
        lines = [*self.children_checked(node), "index = 0",
                 f"if {n}.status is not RUNNING:", f"    {n}.current_child = {k[0]}"]
        for c in kids:
            lines += _indent(self.stop_invalid(c))
        lines += _indent(self.initialised(node))
        lines += [f"elif {n}.memory and {n}.current_child is not None:",
                  f"    index = l{n[1:]}.index({n}.current_child)",
                  "else:", f"    {n}.current_child = {k[0]}"]
        for i, c in enumerate(kids):
            tick, react = self.tick_child(c, "_NOT_SUCCESS")
            later = [line for d in kids[i + 1:] for line in self.stop_invalid(d)]
            halt = ([f"if not {n}.memory:", *_indent(later)] if later else []) + [
                "if s is not RUNNING:", "    if s is INVALID:", f"        {n}.stop(s)",
                "    else:", *_indent(_indent(self.stopped(node, "s"))),
                "else:", f"    {n}.status = s", "return"]
            step = [*tick, f"if {react}:", *_indent(halt)]
            if i + 1 < len(kids):
                step.append(f"{n}.current_child = {k[i + 1]}")
            lines += [f"if index <= {i}:", *_indent(step)]
        return lines + self.stopped(node, "SUCCESS")

    def _selector(self, node: behaviour.Behaviour) -> list[str]:
        n, kids = self.name(node), node.children
        k = [self.name(c) for c in kids]
        lines = [*self.children_checked(node), f"if {n}.status is not RUNNING:",
                 f"    {n}.current_child = {k[0]}", *_indent(self.initialised(node)),
                 "index = 0", f"if {n}.memory:", f"    index = l{n[1:]}.index({n}.current_child)"]
        for i, c in enumerate(kids[:-1]):
            lines += _indent([f"if index > {i}:", *_indent(self.stop_invalid(c))])
        lines.append(f"previous = {n}.current_child")
        for i, c in enumerate(kids):
            tick, react = self.tick_child(c, "_SELECTED")
            later = [line for d in kids[i + 1:] for line in self.stop_invalid(d)]
            select = [f"{n}.current_child = {k[i]}"]
            if later:
                select += [f"if previous is not {k[i]}:", *_indent(later)]
            select += ["if s is SUCCESS:", *_indent(self.stopped(node, "SUCCESS")),
                       "else:", f"    {n}.status = s", "return"]
            lines += [f"if index <= {i}:", *_indent([*tick, f"if {react}:", *_indent(select)])]
        return [*lines, *self.stopped(node, "FAILURE"), f"{n}.current_child = {k[-1]}"]

    def _parallel(self, node: behaviour.Behaviour) -> list[str]:
        n, kids = self.name(node), node.children
        validate = f"{n}.validate_policy_configuration()"
        if (getattr(node.__class__, "validate_policy_configuration", None)
                is composites.Parallel.validate_policy_configuration):
            # py_trees' check finds nothing to check for the other policies.
            validate = f"if isinstance({n}.policy, _SuccessOnSelected):\n    {validate}"
        lines = [*self.children_checked(node), *validate.split("\n"),
                 f"if {n}.status is not RUNNING:"]
        for c in kids:
            lines += _indent(self.stop_invalid(c))
        lines += [f"    {n}.current_child = None", *_indent(self.initialised(node)),
                  f"sync = {n}.policy.synchronise"]
        for c in kids:
            tick, _ = self.tick_child(c, "_NOTHING")
            lines += [f"if not (sync and {self.name(c)}.status is SUCCESS):", *_indent(tick)]
        return [*lines, *self.concluded(node)]

    def concluded(self, node: behaviour.Behaviour) -> list[str]:
        """Parallel._conclude, with Parallel.stop(s) for s SUCCESS or FAILURE."""
        n, kids = self.name(node), node.children
        k = [self.name(c) for c in kids]
        lines = [f"{n}.current_child = {k[-1]}"]
        for i, name in enumerate(k):
            lines += [f"{'if' if i == 0 else 'elif'} {name}.status is FAILURE:",
                      f"    {n}.current_child = {name}", "    s = FAILURE"]
        lines += ["else:", f"    s = {n}._policy_verdict(l{n[1:]})"]
        halt: list[str] = []
        for kid, name in zip(kids, k, strict=True):
            halt += [f"if {name}.status is RUNNING:", *_indent(self.stopped_invalid(kid))]
        term = [f"{n}.terminate(s)"] if self.flag(node, "_calls_term") else []
        stop = [f"if _pt_logging.level < _INFO or {_patched(n, 'stop')}:", f"    {n}.stop(s)",
                "else:", *_indent([*halt, *term, f"{n}.status = s", f"{n}._iterator = None"])]
        return [*lines, "if s is not RUNNING:", *_indent(stop), f"{n}.status = s"]

    def _decorated(self, node: behaviour.Behaviour) -> list[str]:
        """Decorator tick after the decorated check: initialise, child, settle."""
        n, child = self.name(node), _decorated(node)
        init = [f"if {n}.status is not RUNNING:", *_indent(self.initialised(node))]
        tick, _ = self.tick_child(child, "_NOTHING")
        return [*(init if self.flag(node, "_calls_init") else []), *tick, *self.settled(node)]

    def settled(self, node: behaviour.Behaviour) -> list[str]:
        """_settle() with the decorator's stop(s) inlined (s not RUNNING)."""
        n, child = self.name(node), _decorated(node)
        c = self.name(child)
        if self.shape(child) == "leaf":
            kill = [*([f"{c}.terminate(INVALID)"] if self.flag(child, "_calls_term") else []),
                    f"{c}.status = INVALID", f"{c}._iterator = None"]
        else:
            kill = self.stopped_invalid(child)
        term = [f"{n}.terminate(s)"] if self.flag(node, "_calls_term") else []
        stop = ["if s is INVALID:", f"    {n}.stop(s)", "else:",
                *_indent([*term, f"if {c}.status is RUNNING:", *_indent(kill)])]
        return [f"s = {n}.update()", "if s.__class__ is not Status:", f"    s = {n}._checked(s)",
                "if s is not RUNNING:", *_indent(stop), f"{n}.status = s"]

    def _checked_decorated(self, node: behaviour.Behaviour) -> list[str]:
        n = self.name(node)
        return [f"if {n}.decorated is not {self.name(_decorated(node))}:",
                f"    return _fallback({n})"]

    def _decorator(self, node: behaviour.Behaviour) -> list[str]:
        return [*self._checked_decorated(node), *self._decorated(node)]

    def _oneshot(self, node: behaviour.Behaviour) -> list[str]:
        n = self.name(node)
        bounce = [f"if {n}.status is not RUNNING:", *_indent(self.initialised(node))]
        return [*self._checked_decorated(node), f"if {n}.final_status:",
                *_indent([*(bounce if self.flag(node, "_calls_init") else []),
                          *self.settled(node)]),
                "else:", *_indent(self._decorated(node))]

    # -- the whole ----------------------------------------------------------------------

    def source(self, walk: dict[int, int] | None = None) -> str:
        """A factory binding one tree's nodes (``_w``, in :func:`_walk` order,
        or the compiler's own) to the functions; it returns the entry ``f0``.

        The functions are shared by every tree of the shape: a tree is one
        list ``W`` (its plan, nodes and children lists), passed
        to each function, which loads the slots it names. A tree thus costs
        one list, not a closure per function and a cell per name: the
        thousands of trees a simulation ticks touch less memory.
        """
        names = set(_REFERENCE.findall("\n".join(self.defs)))
        order = sorted(names, key=lambda p: (int(p[1:]), p[0] == "l"))
        slot = {ref: k + 1 for k, ref in enumerate(order)}
        items: list[str] = ["_plan"]
        for ref in order:
            i = int(ref[1:])
            at = i if walk is None else walk[id(self.nodes[i])]
            items.append(f"_w[{at}]" if ref[0] == "n" else f"_w[{at}].children")
        funcs: list[str] = []
        for d in self.defs:
            head, _, body = d.partition("\n")
            used = sorted(set(_REFERENCE.findall(body)), key=order.index)
            body = _CALL.sub(r"\1(W)", body).replace("_fallback(", "_fallback(W, ")
            loads = [f"    {ref} = W[{slot[ref]}]" for ref in used]
            funcs.append("\n".join([head.replace("():", "(W):"), *loads, body]))
        bind = ["def _bind(_plan, _w):",
                "    return _partial(f0, [" + ", ".join(items) + "])"]
        return "\n".join([*funcs, *bind]) + "\n"


#: A subtree's shape (classes, child counts, shared nodes, in _walk order).
Signature: TypeAlias = tuple[Any, ...]
#: The factories of compiled ticks, by shape: ``factory(plan, walk)`` -> tick.
_SHAPES: dict[Signature, Callable[[_Plan, list[behaviour.Behaviour]], Callable[[], None]]] = {}
#: How many subtrees had their code generated (the rest reused a shape's).
_COUNTS = {"generated": 0, "bound": 0}


def compile_counts() -> dict[str, int]:
    """How many compiled ticks were generated (one per shape) and bound (one per tree).

    >>> import py_trees
    >>> before = compile_counts()
    >>> for _ in range(3):
    ...     Inverter("i", py_trees.behaviours.Success("s")).tick_once()
    >>> after = compile_counts()
    >>> after["bound"] - before["bound"], after["generated"] - before["generated"] <= 1
    (3, True)
    """
    return dict(_COUNTS)


#: What _walk does with a node of each class: 0 stop (ticked as a whole),
#: 1 recurse into ``decorated``, 2 into ``children`` (0 when there are none).
_WALK_KINDS: dict[type, int] = {}


def _walk_kind(cls: type) -> int:
    kind = _WALK_KINDS.get(cls)
    if kind is None:
        shape = getattr(cls, "_lean_shape", None) if issubclass(cls, _Lean) else None
        kind = _WALK_KINDS[cls] = (1 if shape in ("decorator", "oneshot") else
                                   2 if shape in ("sequence", "selector", "parallel") else 0)
    return kind


def _walk(root: behaviour.Behaviour) -> tuple[Signature, list[behaviour.Behaviour]]:
    """The subtree's shape signature and its nodes, in the compiler's reach
    (pre-order).

    Everything the generated code depends on is in the signature: each
    node's class (for lean nodes: what it unrolls to and which hooks it
    calls), each composite's child count, and where a node recurs.
    """
    nodes: list[behaviour.Behaviour] = []
    sig: list[Any] = []
    stack = [root]
    kinds, pop, push, extend = _WALK_KINDS, stack.pop, stack.append, stack.extend
    add, mark = nodes.append, sig.append
    while stack:
        node = pop()
        add(node)
        cls = node.__class__
        kind = kinds.get(cls)
        if kind is None:
            kind = _walk_kind(cls)
        if kind == 2:
            kids = node.children
            mark((cls, len(kids)))
            extend(reversed(kids))
        else:
            mark(cls)
            if kind == 1:
                push(cast(decorators.Decorator, node).decorated)
    if len(set(map(id, nodes))) != len(nodes):
        return _walk_shared(root)
    return tuple(sig), nodes


def _walk_shared(root: behaviour.Behaviour) -> tuple[Signature, list[behaviour.Behaviour]]:
    """_walk for a subtree reaching some node twice: it is marked (by its
    index) where it recurs, and walked once."""
    nodes: list[behaviour.Behaviour] = []
    seen: dict[int, int] = {}
    sig: list[Any] = []
    stack = [root]
    while stack:
        node = stack.pop()
        at = seen.get(id(node))
        if at is not None:
            sig.append(at)
            continue
        seen[id(node)] = len(nodes)
        nodes.append(node)
        cls = node.__class__
        kind = _walk_kind(cls)
        if kind == 2:
            kids = node.children
            sig.append((cls, len(kids)))
            stack.extend(reversed(kids))
        else:
            sig.append(cls)
            if kind == 1:
                stack.append(cast(decorators.Decorator, node).decorated)
    return tuple(sig), nodes


def _compile(node: _LeanNode) -> _Plan:
    """The quiet tick of ``node``'s subtree: compiled, or its generic method.

    The code is generated once per shape; each tree binds its own nodes.
    """
    plan = _Plan()
    if _Compiler.shape(node) in (None, "leaf"):
        plan.tick = node._tick_direct
        return plan
    sig, nodes = _walk(node)
    factory = _SHAPES.get(sig)
    if factory is None:
        compiler = _Compiler(node)
        _COUNTS["generated"] += 1
        src = compiler.source({id(n): i for i, n in enumerate(nodes)})
        factory = _ENTRIES.get(src)
        if factory is None:
            if len(_ENTRIES) >= _MAX_ENTRIES:
                _ENTRIES.clear()
            namespace: dict[str, Any] = dict(_GENERATED_GLOBALS)
            exec(compile(src, "<mapfocus.bt.lean compiled tick>", "exec"), namespace)
            factory = _ENTRIES[src] = namespace["_bind"]
        if len(_SHAPES) >= _MAX_ENTRIES:
            _SHAPES.clear()
        _SHAPES[sig] = factory
    _COUNTS["bound"] += 1
    plan.tick = factory(plan, nodes)
    return plan


# -- BehaviourTree --------------------------------------------------------------


class _PendingTick:
    """Pre-tick handler: tells a lean root that BehaviourTree.tick() is next."""

    def __call__(self, tree: trees.BehaviourTree) -> None:
        root = tree.root
        if isinstance(root, _Lean):  # only _LeanNode is one
            cast(_LeanNode, root)._bt = tree


_PENDING_TICK = _PendingTick()


def attach(tree: trees.BehaviourTree) -> trees.BehaviourTree:
    """Let the tree's lean root skip the yields and the walk nobody visits.

    Adds a pre-tick handler (idempotent); the tree stays a plain
    :class:`py_trees.trees.BehaviourTree`, ticked by its own ``tick()``.
    """
    if _PENDING_TICK not in tree.pre_tick_handlers:
        tree.add_pre_tick_handler(_PENDING_TICK)
    return tree


class BehaviourTree(trees.BehaviourTree):
    """py_trees' BehaviourTree, :func:`attach`-ed, whose ``tick()`` goes
    straight to a lean root's compiled tick when nothing could tell.

    That is when the tree has no visitor and no pre-tick handler but the
    attachment's, no one-shot pre-tick handler is passed, and the root is a
    lean node of the library's own tick and walk (py_trees' logging above
    DEBUG): py_trees' ``tick()`` would then run no visitor and consume the
    root's ``tick()`` and ``iterate()`` generators for nothing, as
    :func:`attach` already makes them. Post-tick handlers and ``count`` are
    as py_trees has them. Otherwise py_trees' own ``tick()`` runs.

    >>> import py_trees
    >>> tree = BehaviourTree(Inverter("not", py_trees.behaviours.Failure("f")))
    >>> seen = []
    >>> tree.add_post_tick_handler(lambda t: seen.append((t.count, t.root.status.value)))
    >>> tree.tick(); tree.tick(); seen
    [(0, 'SUCCESS'), (1, 'SUCCESS')]
    """

    def __init__(self, root: behaviour.Behaviour) -> None:
        super().__init__(root)
        attach(self)

    def tick(self, pre_tick_handler: Callable[[trees.BehaviourTree], None] | None = None,
             post_tick_handler: Callable[[trees.BehaviourTree], None] | None = None) -> None:
        """Tick once, running the handlers (py_trees' ``tick()``, for less)."""
        root, pre = self.root, self.pre_tick_handlers
        if (pre_tick_handler is not None or self.visitors or len(pre) > 1
                or (pre and pre[0] is not _PENDING_TICK) or not isinstance(root, _Lean)
                or pt_logging.level < _INFO):
            return super().tick(pre_tick_handler, post_tick_handler)
        node = cast(_LeanNode, root)
        if node._direct is None or not node._lean_iterate:
            return super().tick(pre_tick_handler, post_tick_handler)
        node._run_direct()
        for handler in self.post_tick_handlers:
            handler(self)
        if post_tick_handler is not None:
            post_tick_handler(self)
        self.count += 1


def behaviour_tree(root: behaviour.Behaviour) -> trees.BehaviourTree:
    """A :class:`BehaviourTree` of ``root`` (py_trees' class, :func:`attach`-ed)."""
    return BehaviourTree(root)


def is_lean(node: behaviour.Behaviour) -> bool:
    """Whether ``node`` is one of the lean classes (or a subclass of one).

    >>> import py_trees
    >>> is_lean(Inverter("i", py_trees.behaviours.Success("s"))), is_lean(
    ...     py_trees.decorators.Inverter("i", py_trees.behaviours.Success("s")))
    (True, False)
    """
    return isinstance(node, _Lean)
