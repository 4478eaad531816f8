"""The ``faults:`` section of a scenario: what goes wrong, when, and to whom.

A scenario may declare named faults, so that the robustness the Map Focus
architecture promises can be measured (issue 13). Each fault has a *kind*,
a *when* and a *whom*:

``kind``
    * ``stop`` -- the robot neither moves, nor sends, nor thinks (its
      Selector and behaviour tree do not run; its sensors and World Modeler
      go on, so a robot that resumes acts on a fresh world model). Its
      gripper opens and the item drops where it is, unless ``keep_grip: true``.
    * ``silence`` -- its radio goes quiet: ``radio: send``, ``receive`` or
      ``both`` (the default).
    * ``blind`` -- one of its declared sensors (``sensor: camera``,
      ``range``, ``gps`` or ``gripper``) gives no readings: the world model
      keeps what it had (the GPS fix stays where it was; a blind gripper
      sensor says nothing is held).
    * ``link`` -- on the messages from ``senders`` to ``receivers`` (robot
      ids; left out: everyone): ``loss`` (probability per delivery), ``delay``
      (extra seconds), ``duplicate`` (probability that a delivery arrives
      twice), ``reorder`` (probability that a delivery is held back by up to
      ``window`` s, so later ones overtake it).
    * ``partition`` -- ``groups:`` (lists of robot ids; the robots no group
      names form one more group) or ``halves: true`` (the team in id order,
      split in two); messages across groups are lost.

*when* (exactly one of ``at``, ``from``, ``after``)
    ``at: T`` (from ``T`` s to the end), ``from: T1`` with ``to: T2`` or
    ``for: D`` (an interval; ``from`` alone lasts to the end), or a trigger
    ``after: {event: ..., delay: D}`` (with ``for: D`` for how long). The
    trigger's events are what the trace and the team know:

    * ``grip`` -- a robot grips an item; with ``role:`` / ``behaviour:``, the
      first moment a robot holds an item while it runs that CB role or
      behaviour ("the first leader to grip": ``{event: grip, role: leader}``;
      in foraging a robot grips during GET-ITEM and leads from its next
      decision);
    * ``deliver`` -- a robot delivers an item home (``role:`` /
      ``behaviour:`` filter on what it runs then);
    * ``start`` -- a robot starts running ``behaviour:`` and/or ``role:``.

    ``robot: ID`` keeps only that robot's events, ``count: N`` waits for the
    N-th one (default the first). The fault starts ``delay`` s after it.
*whom* (``stop``, ``silence``, ``blind``)
    ``robots: [r1, r3]``, or ``any: 2`` (drawn from the faults' own random
    stream, seeded from the scenario seed), or ``all: true`` (every robot,
    whatever the team size a sweep gives), or, with ``after:`` and none of
    them, the robot of the trigger's event.

Names make ``--set faults.NAME.PARAM=VALUE`` natural (``mapfocus experiment``'s
``--set`` / ``--vary``): every key above is a parameter
(``faults.cut.for``, ``faults.down.after.delay``), and a changed fault is
checked again as a whole (:func:`override_fault`).

>>> from mapfocus.diagnostics import Diagnostics
>>> sink = Diagnostics()
>>> faults = check_faults_text("down: {kind: stop, robots: [r1], at: 30}", sink,
...                            roster={"r0": "bot", "r1": "bot"})
>>> faults[0].name, faults[0].kind, faults[0].start, faults[0].robots
('down', 'stop', 30.0, ('r1',))
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from decimal import Decimal
from typing import Any

from mapfocus.diagnostics import Diagnostics, did_you_mean
from mapfocus.lang.schema import (
    INVALID,
    Bool,
    Custom,
    Field,
    Float,
    Int,
    Invalid,
    List,
    Map,
    MapOf,
    Str,
)
from mapfocus.lang.yamlsource import MapNode, Node, SeqNode, load_yaml

__all__ = [
    "FAULTS_SCHEMA",
    "FAULT_KINDS",
    "FAULT_PARAMETERS",
    "FAULT_SCHEMA",
    "FAULT_SENSORS",
    "TRIGGER_EVENTS",
    "FaultSpec",
    "Trigger",
    "Vocabulary",
    "build_faults",
    "check_faults",
    "check_faults_text",
    "override_fault",
]

#: The kinds of fault.
FAULT_KINDS: tuple[str, ...] = ("stop", "silence", "blind", "link", "partition")
#: The sensors a ``blind`` fault may name (the keys of a robot type's ``sensors:``).
FAULT_SENSORS: tuple[str, ...] = ("camera", "range", "gps", "gripper")
#: The events a trigger (``after:``) waits for.
TRIGGER_EVENTS: tuple[str, ...] = ("grip", "deliver", "start")

#: The keys each kind uses beyond the common ones (kind, when, whom).
_KIND_KEYS: dict[str, tuple[str, ...]] = {
    "stop": ("keep_grip",),
    "silence": ("radio",),
    "blind": ("sensor",),
    "link": ("senders", "receivers", "loss", "delay", "duplicate", "reorder", "window"),
    "partition": ("groups", "halves"),
}
_WHOM_KINDS = ("stop", "silence", "blind")


@dataclass(frozen=True)
class Trigger:
    """What starts a fault: the ``count``-th ``event`` matching the filters, plus ``delay`` s."""

    event: str
    role: str | None = None
    behaviour: str | None = None
    robot: str | None = None
    count: int = 1
    delay: float = 0.0


@dataclass(frozen=True)
class FaultSpec:
    """One fault of the ``faults:`` section (see the module docstring).

    ``start`` (s) is None for a triggered fault; ``duration`` (s) None lasts to
    the end (``to:`` is turned into a duration). ``raw`` is the fault as the
    file wrote it (plain values), what an override changes and checks again.
    """

    name: str
    kind: str
    start: float | None = None
    duration: float | None = None
    trigger: Trigger | None = None
    robots: tuple[str, ...] | None = None
    any: int | None = None
    every: bool = False
    keep_grip: bool = False
    radio: str = "both"
    sensor: str | None = None
    senders: tuple[str, ...] | None = None
    receivers: tuple[str, ...] | None = None
    loss: float = 0.0
    delay: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0
    window: float = 0.5
    groups: tuple[tuple[str, ...], ...] | None = None
    halves: bool = False
    raw: Mapping[str, Any] = field(default_factory=dict, compare=False, hash=False, repr=False)


@dataclass(frozen=True)
class Vocabulary:
    """What the team's rule files name: a trigger's ``behaviour:`` and ``role:`` are checked
    against them (None: not checked, e.g. when a rule file failed to load)."""

    behaviours: frozenset[str]
    roles: frozenset[str]


def _number(*, ge: float = 0.0, le: float | None = None, gt: bool = False) -> Custom[float]:
    """A finite number ``>= ge`` (``> ge`` with ``gt``), ``<= le`` if given."""
    low = f"{'>' if gt else '>='} {ge:g}"
    bounds = low if le is None else f"in {'(' if gt else '['}{ge:g}, {le:g}]"

    def check(node: Node, sink: Diagnostics, key_path: str) -> float | Invalid:
        value = Float().check(node, sink, key_path)
        if value is INVALID:
            return INVALID
        if value != value or value in (float("inf"), float("-inf")) or (
                value <= ge if gt else value < ge) or (le is not None and value > le):
            sink.error(node.mark, "range", f"expected a finite number {bounds}, got "
                       f"{getattr(node, 'value', value)}", key_path=key_path or None)
            return INVALID
        return float(value)

    json_schema: dict[str, Any] = {"type": "number",
                                   ("exclusiveMinimum" if gt else "minimum"): ge}
    if le is not None:
        json_schema["maximum"] = le
    return Custom(check, name="float", json=json_schema)


_TIME, _DURATION = _number(), _number(gt=True)
_PROBABILITY = _number(le=1.0)
_IDS = List(Str(), min_len=1)

_TRIGGER = Map({
    "event": Field(Str(enum=TRIGGER_EVENTS), required=True,
                   doc="grip (a robot grips an item), deliver (a robot delivers one), "
                       "start (a robot starts a behaviour or role)"),
    "role": Field(Str(), doc="only robots running this CB role"),
    "behaviour": Field(Str(), doc="only robots running this behaviour"),
    "robot": Field(Str(), doc="only this robot's events"),
    "count": Field(Int(min=1), doc="the N-th matching event (default 1)"),
    "delay": Field(_TIME, doc="s after the event (default 0)"),
}, name="fault trigger")

#: The shape of one fault (which keys apply to which kind is checked apart).
FAULT_SCHEMA = Map({
    "kind": Field(Str(enum=FAULT_KINDS), required=True,
                  doc="stop, silence, blind, link or partition"),
    "at": Field(_TIME, doc="s: from then to the end"),
    "from": Field(_TIME, doc="s: the interval's start (with to or for)"),
    "to": Field(_TIME, doc="s: the interval's end"),
    "for": Field(_DURATION, doc="s: how long the fault lasts"),
    "after": Field(_TRIGGER, doc="a trigger: the fault starts after an event"),
    "robots": Field(_IDS, doc="the robots it strikes (stop, silence, blind)"),
    "any": Field(Int(min=1), doc="that many robots, drawn from the faults' seed"),
    "all": Field(Bool(), doc="every robot of the team, whatever its size"),
    "keep_grip": Field(Bool(), doc="stop: the gripper keeps its item (default false)"),
    "radio": Field(Str(enum=("send", "receive", "both")), doc="silence: which half"),
    "sensor": Field(Str(enum=FAULT_SENSORS), doc="blind: the sensor"),
    "senders": Field(_IDS, doc="link: messages from these robots (default everyone)"),
    "receivers": Field(_IDS, doc="link: to these robots (default everyone)"),
    "loss": Field(_PROBABILITY, doc="link: probability a delivery is lost"),
    "delay": Field(_TIME, doc="link: extra delivery delay (s)"),
    "duplicate": Field(_PROBABILITY, doc="link: probability a delivery arrives twice"),
    "reorder": Field(_PROBABILITY, doc="link: probability a delivery is held back"),
    "window": Field(_DURATION, doc="link: the most a reordered delivery is held back (s, "
                                   "default 0.5)"),
    "groups": Field(List(_IDS, min_len=1), doc="partition: lists of robot ids"),
    "halves": Field(Bool(), doc="partition: the team in id order, split in two"),
}, name="fault")

#: Every parameter of a fault as an override names it (``after.KEY`` for the
#: trigger's), with its type: what ``--set faults.NAME.PARAM=...`` is typed by.
FAULT_PARAMETERS: dict[str, Any] = {
    **{k: float for k in ("at", "from", "to", "for", "loss", "delay", "duplicate", "reorder",
                          "window", "after.delay")},
    **{k: int for k in ("any", "after.count")},
    **{k: bool for k in ("keep_grip", "halves", "all")},
    **{k: str for k in ("kind", "radio", "sensor", "after.event", "after.role",
                        "after.behaviour", "after.robot")},
    **{k: list[str] for k in ("robots", "senders", "receivers")},
    "groups": list[list[str]],
}

#: The ``faults:`` section: fault name -> fault.
FAULTS_SCHEMA = MapOf(FAULT_SCHEMA, key=Str(pattern=r"[A-Za-z_][A-Za-z0-9_-]*"))

#: ``error(steps, code, message, hint)``: where ``steps`` go below ``faults``.
ErrorFn = Callable[[tuple[str | int, ...], str, str, str | None], None]


def check_faults(faults: Mapping[str, Any], error: ErrorFn, *, roster: Mapping[str, str],
                 devices: Mapping[str, Iterable[str]] | None = None,
                 vocabulary: Vocabulary | None = None) -> None:
    """The checks a fault needs beyond its shape, every problem at once.

    ``faults`` is the section as the schema checked it; ``roster`` maps each
    robot id of the team to its type, ``devices`` each type to the devices
    it lacks (``camera: none``); ``error`` records one diagnostic at a key
    path below ``faults``.
    """
    for name, fault in faults.items():
        if isinstance(fault, dict):
            _Fault(name, fault, error, roster, devices or {}, vocabulary).check()


class _Fault:
    def __init__(self, name: str, v: dict[str, Any], error: ErrorFn,
                 roster: Mapping[str, str], lacking: Mapping[str, Iterable[str]],
                 vocabulary: Vocabulary | None) -> None:
        self.name, self.v, self._error = name, v, error
        self.roster, self.lacking, self.vocabulary = roster, lacking, vocabulary
        self.kind = v.get("kind")

    def error(self, key: tuple[str | int, ...], code: str, message: str,
              hint: str | None = None) -> None:
        self._error((self.name, *key), code, message, hint)

    def check(self) -> None:
        if not isinstance(self.kind, str):
            return
        self.keys()
        self.when()
        self.whom()
        for key in ("senders", "receivers"):
            self.ids(key, self.v.get(key))
        self.kind_specific()

    def keys(self) -> None:
        """Keys that belong to another kind."""
        kind = str(self.kind)
        for key in self.v:
            owner = next((k for k, keys in _KIND_KEYS.items() if key in keys), None)
            if owner is not None and owner != kind:
                self.error((key,), "fault-key", f"'{key}' does not apply to a {kind} "
                           f"fault (it is for {owner} faults)",
                           hint=f"keys of a {kind} fault: " + ", ".join(_KIND_KEYS[kind]))
            if key in ("robots", "any", "all") and self.kind not in _WHOM_KINDS:
                hint = ("name the senders and receivers" if self.kind == "link"
                        else "name the groups, or say halves: true")
                self.error((key,), "fault-key", f"'{key}' does not apply to a {self.kind} "
                           "fault", hint=hint)

    def when(self) -> None:
        starts = [k for k in ("at", "from", "after") if k in self.v]
        if not starts:
            self.error((), "fault-when", f"fault '{self.name}' says not when it starts",
                       hint="give 'at: T', 'from: T' (with 'to:' or 'for:'), or 'after: "
                            "{event: ...}'")
            return
        if len(starts) > 1:
            self.error((starts[1],), "fault-when", f"fault '{self.name}' gives both "
                       f"'{starts[0]}' and '{starts[1]}': one start only")
            return
        if starts[0] == "at":
            for key in ("to", "for"):
                if key in self.v:
                    self.error((key,), "fault-when", f"'at' lasts to the end: '{key}' needs "
                               "'from' instead", hint="write 'from: T' for an interval")
        if "to" in self.v and "for" in self.v:
            self.error(("for",), "fault-when", "give 'to' or 'for', not both")
        if "to" in self.v and starts[0] == "after":
            self.error(("to",), "fault-when", "a triggered fault ends after 'for: D', not "
                       "at a time")
        start, end = self.v.get("from"), self.v.get("to")
        if isinstance(start, float) and isinstance(end, float) and end <= start:
            self.error(("to",), "fault-when", f"the fault ends ({end:g} s) before it "
                       f"starts ({start:g} s)")
        after = self.v.get("after")
        if isinstance(after, dict):
            self.trigger(after)

    def trigger(self, after: dict[str, Any]) -> None:
        if after.get("event") == "start" and "role" not in after and "behaviour" not in after:
            self.error(("after",), "fault-trigger", "a 'start' trigger names the behaviour "
                       "or role started", hint="add 'behaviour: NAME' or 'role: NAME'")
        robot = after.get("robot")
        if isinstance(robot, str):
            self.known_robot(("after", "robot"), robot)
        if self.vocabulary is None:
            return
        for key, known in (("behaviour", self.vocabulary.behaviours),
                           ("role", self.vocabulary.roles)):
            name = after.get(key)
            if isinstance(name, str) and name not in known:
                self.error(("after", key), f"unknown-{key}",
                           f"no rule file of the team has a {key} '{name}'",
                           hint=did_you_mean(name, known) or (
                               f"{key}s: " + ", ".join(sorted(known)) if known else None))

    def whom(self) -> None:
        if self.kind not in _WHOM_KINDS:
            return
        robots, count = self.v.get("robots"), self.v.get("any")
        given = [k for k in ("robots", "any", "all") if k in self.v]
        if len(given) > 1:
            self.error((given[1],), "fault-whom",
                       f"give one of 'robots', 'any' and 'all', not {' and '.join(given)}")
        elif not given and "after" not in self.v:
            self.error((), "fault-whom", f"fault '{self.name}' says not whom it strikes",
                       hint="give 'robots: [ID, ...]', 'any: N' or 'all: true' (with "
                            "'after:' the trigger's robot is the default)")
        elif self.v.get("all") is False:
            self.error(("all",), "fault-whom", "'all: false' strikes nobody",
                       hint="leave 'all' out and give 'robots' or 'any'")
        self.ids("robots", robots)
        if isinstance(count, int) and count > len(self.roster):
            self.error(("any",), "fault-whom", f"any: {count} robots, but the team has "
                       f"{len(self.roster)}")

    def ids(self, key: str, ids: Any) -> None:
        if isinstance(ids, list):
            for i, rid in enumerate(ids):
                if isinstance(rid, str):
                    self.known_robot((key, i), rid)

    def known_robot(self, key: tuple[str | int, ...], rid: str) -> bool:
        if rid in self.roster:
            return True
        self.error(key, "unknown-robot", f"no robot '{rid}' in the team",
                   hint=did_you_mean(rid, self.roster) or "robots: " + ", ".join(self.roster))
        return False

    def kind_specific(self) -> None:
        v = self.v
        if self.kind == "blind" and "sensor" not in v:
            self.error((), "missing-key", "a blind fault names its 'sensor'",
                       hint="one of " + ", ".join(FAULT_SENSORS))
        sensor = v.get("sensor")
        if self.kind == "blind" and isinstance(sensor, str) and isinstance(v.get("robots"), list):
            for i, rid in enumerate(v["robots"]):
                rtype = self.roster.get(rid) if isinstance(rid, str) else None
                if rtype is not None and sensor in set(self.lacking.get(rtype, ())):
                    self.error(("robots", i), "missing-capability",
                               f"robot '{rid}' (type '{rtype}') has no {sensor} to blind")
        if self.kind == "link" and not any(
                isinstance(v.get(k), float) and v[k] > 0
                for k in ("loss", "delay", "duplicate", "reorder")):
            self.error((), "fault-link", f"link fault '{self.name}' changes nothing",
                       hint="give loss, delay, duplicate or reorder")
        if self.kind == "partition":
            self.partition()

    def partition(self) -> None:
        groups, halves = self.v.get("groups"), self.v.get("halves")
        if ("groups" in self.v) == bool(halves is True):
            self.error((), "fault-partition", "a partition gives 'groups' or "
                       "'halves: true' (one of them)")
        if not isinstance(groups, list):
            return
        seen: dict[str, int] = {}
        for g, group in enumerate(groups):
            if not isinstance(group, list):
                continue
            for i, rid in enumerate(group):
                if not isinstance(rid, str) or not self.known_robot(("groups", g, i), rid):
                    continue
                if rid in seen:
                    self.error(("groups", g, i), "fault-partition",
                               f"robot '{rid}' is already in group {seen[rid]}")
                seen.setdefault(rid, g)


def build_faults(faults: Mapping[str, Any]) -> tuple[FaultSpec, ...]:
    """The :class:`FaultSpec` s of a checked ``faults:`` section, by name."""
    return tuple(_build(name, dict(v)) for name, v in sorted(faults.items()))


def _ids(value: Any) -> tuple[str, ...] | None:
    return None if value is None else tuple(value)


def _build(name: str, v: dict[str, Any]) -> FaultSpec:
    after = v.get("after")
    trigger = None if after is None else Trigger(
        after["event"], after.get("role"), after.get("behaviour"), after.get("robot"),
        after.get("count", 1), float(after.get("delay", 0.0)))
    start = v.get("at", v.get("from"))
    duration = v.get("for")
    if "to" in v and start is not None:
        duration = v["to"] - start
    groups = v.get("groups")
    return FaultSpec(
        name, v["kind"], start=None if start is None else float(start),
        duration=None if duration is None else float(duration), trigger=trigger,
        robots=_ids(v.get("robots")), any=v.get("any"), every=bool(v.get("all", False)),
        keep_grip=v.get("keep_grip", False),
        radio=v.get("radio", "both"), sensor=v.get("sensor"),
        senders=_ids(v.get("senders")), receivers=_ids(v.get("receivers")),
        loss=float(v.get("loss", 0.0)), delay=float(v.get("delay", 0.0)),
        duplicate=float(v.get("duplicate", 0.0)), reorder=float(v.get("reorder", 0.0)),
        window=float(v.get("window", 0.5)),
        groups=None if groups is None else tuple(tuple(g) for g in groups),
        halves=bool(v.get("halves", False)), raw=v)


def check_faults_text(text: str, sink: Diagnostics, *, roster: Mapping[str, str],
                      name: str = "<faults>",
                      devices: Mapping[str, Iterable[str]] | None = None,
                      vocabulary: Vocabulary | None = None) -> tuple[FaultSpec, ...] | None:
    """Check a ``faults:`` section given as YAML text (its own document): the
    faults, or None with the problems in ``sink``."""
    first = len(sink.items)
    root = load_yaml(name, text=text, diagnostics=sink)
    if root is None:
        return None
    value = FAULTS_SCHEMA.check(root, sink, "faults")
    if value is INVALID or len(sink.items) > first:
        return None

    def error(steps: tuple[str | int, ...], code: str, message: str,
              hint: str | None) -> None:
        sink.error(_mark(root, steps), code, message, hint=hint,
                   key_path=_path(("faults", *steps)))

    check_faults(value, error, roster=roster, devices=devices, vocabulary=vocabulary)
    if len(sink.items) > first:
        return None
    return build_faults(value)


def _mark(root: Node, steps: tuple[str | int, ...]) -> Any:
    node = root
    for step in steps:
        nxt: Node | None = None
        if isinstance(step, int) and isinstance(node, SeqNode) and step < len(node.items):
            nxt = node.items[step]
        elif isinstance(step, str) and isinstance(node, MapNode):
            nxt = node.get(step)
        if nxt is None:
            break
        node = nxt
    return node.mark


def _path(steps: Iterable[str | int]) -> str:
    out = ""
    for step in steps:
        out += f"[{step}]" if isinstance(step, int) else (f".{step}" if out else step)
    return out


def _plain(value: Any) -> Any:
    """``value`` with floats as exact decimals (the loader reads them back exactly)."""
    if isinstance(value, float):
        return _Decimal(format(Decimal(repr(value)), "f"))
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


class _Decimal(str):
    """A number written out as it is (see :func:`_json`)."""


def _json(value: Any) -> str:
    """``value`` as JSON (which YAML reads), numbers written positionally."""
    if isinstance(value, _Decimal):
        return str(value)
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(k)}: {_json(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(_json(v) for v in value) + "]"
    return json.dumps(value)


def override_fault(faults: tuple[FaultSpec, ...], key: str, value: Any, *,
                   roster: Mapping[str, str],
                   devices: Mapping[str, Iterable[str]] | None = None,
                   vocabulary: Vocabulary | None = None) -> tuple[FaultSpec, ...]:
    """``faults`` with ``faults.NAME.PARAM`` (``key``; ``PARAM`` may be
    ``after.KEY``) set to ``value``, the changed fault checked again whole
    (against ``roster``, ``devices`` and ``vocabulary`` as :func:`check_faults`);
    a :class:`ValueError` naming the override if it is not a fault parameter,
    names no fault, or makes the fault invalid.

    >>> down = check_faults_text("down: {kind: stop, robots: [r0], at: 30}", Diagnostics(),
    ...                          roster={"r0": "bot"})
    >>> override_fault(down, "faults.down.at", 45, roster={"r0": "bot"})[0].start
    45.0
    >>> override_fault(down, "faults.dwn.at", 45, roster={"r0": "bot"})
    Traceback (most recent call last):
    ...
    ValueError: faults.dwn.at: the scenario has no fault 'dwn' (faults: down); did you mean 'down'?
    """
    parts = key.split(".")
    names = {f.name: f for f in faults}
    if len(parts) < 3 or parts[0] != "faults" or not all(parts):
        raise ValueError(f"{key}: a fault parameter is written faults.NAME.PARAM")
    name, param = parts[1], parts[2:]
    if name not in names:
        hint = did_you_mean(name, names)
        raise ValueError(f"{key}: the scenario has no fault '{name}' (faults: "
                         f"{', '.join(sorted(names)) or 'none'})" + (f"; {hint}" if hint else ""))
    allowed = FAULT_SCHEMA.fields if len(param) == 1 else (
        _TRIGGER.fields if param[0] == "after" and len(param) == 2 else {})
    if param[-1] not in allowed:
        hint = did_you_mean(param[-1], allowed)
        raise ValueError(f"{key}: '{'.'.join(param)}' is not a fault parameter"
                         + (f"; {hint}" if hint else "; parameters: " + ", ".join(
                             FAULT_SCHEMA.fields)))
    raw = json.loads(json.dumps(dict(names[name].raw)))
    where = raw
    for step in param[:-1]:
        where = where.setdefault(step, {})
        if not isinstance(where, dict):  # pragma: no cover - the checked raw has dicts here
            raise ValueError(f"{key}: '{step}' is not a mapping")
    where[param[-1]] = value
    sink = Diagnostics()
    text = _json({name: _plain(raw)})
    rebuilt = check_faults_text(text, sink, roster=roster, name=f"--set {key}",
                                devices=devices, vocabulary=vocabulary)
    if rebuilt is None:
        problems = "; ".join(d.message + (f" (at {d.key_path})" if d.key_path else "")
                             for d in sink.sorted())
        raise ValueError(f"{key}={value!r}: {problems}")
    return tuple(rebuilt[0] if f.name == name else f for f in faults)
