"""Typed overrides: what ``--set NAME=VALUE`` and ``--vary NAME=V1,V2`` mean.

A sweep (and ``mapfocus run``) overrides a scenario through the keywords of
:meth:`~mapfocus.lang.scenario.Scenario.with_overrides`. The command line
gives every value as text; what the text means depends on the parameter it
sets, so each value is typed by that parameter's annotation, never guessed
from the text alone (``focus_exempt=item`` is the list ``["item"]``, not the
string ``"item"`` that a list parameter would split into characters):

``int``
    an integer (``items=6``; ``2.5`` and ``lots`` are refused);
``float``
    a finite number (``compute_rate=10``, ``1e3``; ``nan``, ``inf`` refused),
    always stored as a float so that ``10`` and ``10.0`` are one run;
``str``
    the text as written (or the string a JSON string literal spells);
``bool``
    ``on``/``off`` (or ``true``/``false``);
a list of ``str``
    a comma list (``item,robot``), a single word (a one-element list), a JSON
    list (``["item"]``) or nothing (the empty list); sorted and without
    duplicates, since the order of a set of types means nothing;
anything else
    JSON if it parses (``0.3``, ``[1, 2]``), else the bare word, checked by
    ``with_overrides`` itself when the sweep is planned.

The command line hands each value over as a :class:`RawValue` (text still
to be typed) and :func:`~mapfocus.experiments.sweep.plan` types it once the
scenario is loaded; a value given to ``plan`` from Python is checked against
the same kinds (:func:`check_override`).

Names ``with_overrides`` does not declare, such as a scenario's fault
parameters (``faults.NAME.PARAM``), are typed the same way when the scenario
says their type: a scenario may offer ``override_types()``, a mapping of
such names to their annotation (``{"faults.stop1.at": float}``); without it
they are parsed as "anything else" above and left to ``with_overrides``.

>>> parse_override("focus_exempt", "item")
['item']
>>> parse_override("focus_exempt", "robot,item")
['item', 'robot']
>>> parse_override("items", "6"), parse_override("compute_rate", "10")
(6, 10.0)
>>> parse_override("items", "2.5")
Traceback (most recent call last):
...
ValueError: items=2.5: expected an integer
>>> split_values("[item,robot],[],robot")
['[item,robot]', '[]', 'robot']
"""

from __future__ import annotations

import functools
import json
import math
import re
import types
import typing
from collections.abc import Mapping
from typing import Any

__all__ = [
    "KINDS",
    "RawValue",
    "check_focus_exempt",
    "check_override",
    "kind_of",
    "override_kinds",
    "parse_override",
    "split_values",
    "typed",
]

#: What each kind of parameter expects, as error messages say it.
KINDS: dict[str, str] = {
    "int": "an integer",
    "float": "a finite number",
    "str": "a word",
    "bool": "on or off",
    "list": "a list of names (a word, a comma list A,B or a JSON list)",
    "any": "a value",
}

_INT = re.compile(r"[+-]?[0-9]+")


class RawValue(str):
    """A value as typed on the command line, not yet typed: the sweep's
    planner types it by the parameter it sets, once the scenario (and so
    the type of every fault parameter) is known (:func:`parse_override`).
    Any other value given to the planner is checked as it is
    (:func:`check_override`).

    >>> typed(RawValue("item"), "focus_exempt"), typed(("item",), "focus_exempt")
    (['item'], ['item'])
    """

    __slots__ = ()


def typed(value: Any, name: str, scenario: Any = None) -> Any:
    """``value`` for override ``name``: parsed if it is a :class:`RawValue`,
    else checked (both typed by ``name``'s kind)."""
    if isinstance(value, RawValue):
        return parse_override(name, str(value), scenario)
    return check_override(name, value, scenario)


def _kind_of_annotation(annotation: Any) -> str:
    """The kind (a key of :data:`KINDS`) of a parameter annotated ``annotation``;
    ``X | None`` is the kind of ``X`` (None means "leave the file's value")."""
    args = [a for a in typing.get_args(annotation) if a is not type(None)]
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        kinds = {_kind_of_annotation(a) for a in args}
        return kinds.pop() if len(kinds) == 1 else "any"
    if annotation is bool:  # before int: a bool is an int to Python
        return "bool"
    if annotation is int:
        return "int"
    if annotation is float:
        return "float"
    if annotation is str:
        return "str"
    if typing.get_origin(annotation) in (list, tuple) and args and all(a in (str, Ellipsis)
                                                                       for a in args):
        return "list"
    return "any"


@functools.cache
def override_kinds() -> dict[str, str]:
    """The kind of every keyword of ``Scenario.with_overrides``, by name.

    >>> override_kinds()["items"], override_kinds()["focus_exempt"]
    ('int', 'list')
    """
    from mapfocus.lang.scenario import Scenario

    hints = typing.get_type_hints(Scenario.with_overrides)
    return {name: _kind_of_annotation(hint) for name, hint in hints.items()
            if name != "return"}


def kind_of(name: str, scenario: Any = None) -> str:
    """The kind of override ``name``: from ``with_overrides``' annotations,
    else from ``scenario.override_types()`` if the scenario offers it, else
    ``'any'``."""
    known = override_kinds().get(name)
    if known is not None:
        return known
    table = getattr(scenario, "override_types", None)
    if callable(table):
        extra: Mapping[str, Any] = table()
        if name in extra:
            return _kind_of_annotation(extra[name])
    return "any"


def split_values(text: str) -> list[str]:
    """``--vary``'s values: split at the commas outside brackets, so that a
    list parameter can be varied over lists (``[item,robot],[]``)."""
    out, depth, start = [], 0, 0
    for i, ch in enumerate(text):
        if ch in "[{":
            depth += 1
        elif ch in "]}":
            depth = max(0, depth - 1)
        elif ch == "," and depth == 0:
            out.append(text[start:i].strip())
            start = i + 1
    out.append(text[start:].strip())
    return out


def _refuse(name: str, shown: str, kind: str) -> ValueError:
    return ValueError(f"{name}={shown}: expected {KINDS[kind]}")


def parse_override(name: str, text: str, scenario: Any = None) -> Any:
    """The value of ``NAME=text`` typed by what ``name`` sets (see the module
    docstring); ``ValueError`` naming the parameter, the text and what is
    expected if the text is not of that kind."""
    kind = kind_of(name, scenario)
    text = text.strip()
    if kind == "int":
        if not _INT.fullmatch(text):
            raise _refuse(name, text, kind)
        return int(text)
    if kind == "float":
        try:
            # float() takes 1_000; YAML 1.2, and so the scenario file, does not
            value = float("_" if "_" in text else text)
        except ValueError:
            raise _refuse(name, text, kind) from None
        return check_override(name, value, scenario, shown=text)
    if kind == "bool":
        if text.lower() in ("on", "true", "yes"):
            return True
        if text.lower() in ("off", "false", "no"):
            return False
        raise _refuse(name, text, kind)
    if kind == "str":
        return _json_string(text)
    if kind == "list":
        return _parse_list(name, text)
    try:
        return json.loads(text)
    except ValueError:
        return text  # a bare word is a string


def _json_string(text: str) -> str:
    """``text``, or the string it spells in JSON (``"exempt-item"`` with its
    quotes, as a shell passes ``'"exempt-item"'``)."""
    if len(text) >= 2 and text[0] == text[-1] == '"':
        try:
            value = json.loads(text)
        except ValueError:
            return text
        if isinstance(value, str):
            return value
    return text


def _parse_list(name: str, text: str) -> list[str]:
    if text.startswith("["):
        if not text.endswith("]"):
            raise _refuse(name, text, "list")
        try:
            value = json.loads(text)
        except ValueError:  # [item,robot]: a list of bare words
            inner = text[1:-1].strip()
            value = [p.strip() for p in inner.split(",")] if inner else []
    else:  # a word, or a comma list; nothing is the empty list
        value = [p.strip() for p in text.split(",")] if text else []
    result: list[str] = check_override(name, value, shown=text)
    return result


def check_override(name: str, value: Any, scenario: Any = None, *,
                   shown: str | None = None) -> Any:
    """``value`` (a Python value, e.g. from :func:`~mapfocus.experiments.sweep.plan`'s
    ``extra``) checked against the kind of ``name`` and normalised: floats
    as floats, lists sorted without duplicates. ``ValueError`` if it is not
    of that kind (a string for a list parameter included: ``"item"`` would be
    taken apart into characters).

    >>> check_override("focus_exempt", ("robot", "item", "robot"))
    ['item', 'robot']
    >>> check_override("focus_exempt", "item")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: focus_exempt='item': expected a list of names (a word, ...)
    """
    kind = kind_of(name, scenario)
    text = shown if shown is not None else repr(value)
    bad = _refuse(name, text, kind)
    if kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise bad
        return value
    if kind == "float":
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(
                value):
            raise bad
        return float(value)
    if kind == "bool":
        if not isinstance(value, bool):
            raise bad
        return value
    if kind == "str":
        if not isinstance(value, str):
            raise bad
        return value
    if kind == "list":
        if not isinstance(value, list | tuple) or not all(
                isinstance(v, str) and v.strip() for v in value):
            raise bad
        return sorted({v.strip() for v in value})
    return value


def check_focus_exempt(names: Any, object_types: Any, *, flag: str = "focus_exempt") -> None:
    """Refuse object types the rule file does not declare, as the scenario
    file's own ``ablation.focus_exempt`` does (``ValueError`` with a
    did-you-mean)."""
    from mapfocus.diagnostics import did_you_mean

    known = sorted(object_types)
    for name in names:
        if name not in known:
            hint = did_you_mean(name, known) or f"declared object types: {', '.join(known)}"
            raise ValueError(f"{flag} {name}: unknown object type '{name}' ({hint})")
