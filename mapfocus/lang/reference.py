"""The reference of everything a file may name: ``mapfocus primitives``.

A rule or behaviour file names four kinds of primitive that it does not
declare itself -- actions (LLBs bind them), the functions conditions call,
the locality metrics of ``focus:`` -- and message kinds, which rule files
declare (``rules/messages.yaml``, installed as ``mapfocus/data/messages.yaml``).
:func:`reference_rows` collects them all, whole, from a plugin bundle and the
message declarations of some rule files, as JSON-able rows; :func:`format_text`
prints them for a terminal and :func:`format_markdown` as the page
``docs/reference.md`` (``mapfocus primitives --builtin --markdown``; a test
checks that the committed page is that command's output).

>>> from mapfocus.lang.plugins import Plugins
>>> rows = reference_rows(Plugins.builtin())
>>> sorted({r["kind"] for r in rows})
['action', 'function', 'message', 'metric']
>>> [r["signature"] for r in rows if r["name"] == "dist"]
['dist(x1: number, y1: number, x2: number, y2: number) -> number']
>>> print(format_text([r for r in rows if r["name"] == "wait"], width=80))
actions:
  wait: Stand still for ``seconds`` of the robot's clock, then SUCCESS.
      seconds: float (required, >= 0) - how long
"""

from __future__ import annotations

import inspect
import os
import textwrap
from collections.abc import Iterable, Mapping, Sequence
from typing import Any, Final

from mapfocus.focus.metrics import Param
from mapfocus.lang.plugins import Plugins
from mapfocus.model.objecttypes import MessageType

__all__ = [
    "DEFAULT_MESSAGES",
    "SECTIONS",
    "format_markdown",
    "format_text",
    "load_messages",
    "reference_rows",
    "wrapped",
]

#: The message declarations read when no rule file is named: the package's copy
#: of ``rules/messages.yaml``.
DEFAULT_MESSAGES: Final = os.path.join(os.path.dirname(os.path.dirname(__file__)), "data",
                                       "messages.yaml")
#: Row kind -> section title, in the order they are printed.
SECTIONS: Final[Mapping[str, str]] = {"action": "actions", "function": "condition functions",
                                      "metric": "locality metrics", "message": "messages"}
_REGENERATE: Final = "mapfocus primitives --builtin --markdown > docs/reference.md"


def load_messages(paths: Sequence[str], plugins: Plugins) -> dict[str, MessageType]:
    """The message kinds the rule files ``paths`` (and their imports) declare,
    by name; :data:`DEFAULT_MESSAGES` when ``paths`` is empty. Raises
    :class:`~mapfocus.errors.ConfigError` (located) for a file that is invalid."""
    from mapfocus.lang.rules import load_rules

    found: dict[str, MessageType] = {}
    for path in paths or [DEFAULT_MESSAGES]:
        found.update(load_rules(path, plugins=plugins).types.message_types)
    return dict(sorted(found.items()))


def reference_rows(plugins: Plugins, messages: Mapping[str, MessageType] | None = None
                   ) -> list[dict[str, Any]]:
    """Every action, condition function, locality metric and message kind, as
    rows ``{"kind", "name", "doc", ...}`` (the ``--json`` output), each
    section sorted by name. ``messages`` defaults to :data:`DEFAULT_MESSAGES`'s."""
    if messages is None:
        messages = load_messages([], plugins)
    rows: list[dict[str, Any]] = [
        {"name": name, "kind": "action", "doc": m.doc,
         "params": {k: _param_json(p) for k, p in m.params.items()},
         "requires": list(m.requires)}
        for name, m in plugins.actions.items()]
    for name, fn in plugins.conditions.items():
        rows.append({"name": name, "kind": "function", "doc": fn.doc,
                     "params": {f"arg{i}": {"kind": k, "required": True}
                                for i, k in enumerate(fn.params)},
                     "returns": fn.returns, "variadic": fn.variadic,
                     "signature": _signature(name, fn.params, fn.returns, fn.variadic, fn.fn)})
    metrics = plugins.metrics
    for name in metrics.names():
        spec = metrics.spec(name) or {}
        rows.append({"name": name, "kind": "metric", "doc": metrics.doc(name),
                     "params": {k: _param_json(p) for k, p in spec.items()}})
    for name, mtype in messages.items():
        rows.append({"name": name, "kind": "message", "doc": mtype.doc,
                     "fields": {f: spec.kind for f, spec in mtype.fields.items()},
                     **_message_extras(mtype)})
    return rows


def _param_json(p: Param) -> dict[str, Any]:
    out: dict[str, Any] = {"kind": p.kind, "required": p.required, "doc": p.doc}
    if not p.required:
        out["default"] = list(p.default) if isinstance(p.default, tuple) else p.default
    out["min"], out["max"] = p.min, p.max
    if p.result is not None:
        out["result"] = p.result
    return out


def _signature(name: str, kinds: Sequence[str], returns: str, variadic: bool,
               fn: Any) -> str:
    """``dist(x1: number, ...) -> number``: the argument names of the Python
    function where it has one per kind, the kinds alone otherwise."""
    try:
        names = [p.name for p in inspect.signature(fn).parameters.values()
                 if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    except (TypeError, ValueError):  # a builtin or callable without a signature
        names = []
    args = ([f"{n}: {k}" for n, k in zip(names, kinds, strict=True)]
            if len(names) == len(kinds) and not variadic else list(kinds))
    if variadic:
        args.append("...")
    return f"{name}({', '.join(args)}) -> {returns}"


def _message_extras(mtype: MessageType) -> dict[str, Any]:
    """What else a message declaration says (its part in the carry rule, the
    intention it tells, what it becomes), as far as it says it."""
    out: dict[str, Any] = {}
    step = getattr(mtype, "support", None)
    if step is not None:
        out["support"] = step
    intention = getattr(mtype, "intention", None)
    if intention is not None:
        about = ("the addressee" if intention.concerns == "addressee"
                 else f"field {intention.concerns}")
        out["intention"] = ("end" if intention.kind is None else
                            f"{intention.kind}, about {about}")
    becomes = getattr(mtype, "becomes", None)
    if becomes is not None:
        at = "EveryWhere" if becomes.at is None else f"field {becomes.at}"
        out["becomes"] = f"{becomes.type} (id: field {becomes.id}, at: {at})"
    return out


def _range(p: Mapping[str, Any]) -> str:
    lo, hi = p.get("min"), p.get("max")
    if lo is not None and hi is not None:
        return f"in [{lo:g}, {hi:g}]"
    if lo is not None:
        return f">= {lo:g}"
    return "" if hi is None else f"<= {hi:g}"


def _kind(p: Mapping[str, Any]) -> str:
    """A parameter's kind; an expression's with the kind its value must have
    (``expr of id``; ``set``'s ``value``: ``expr of var's kind``)."""
    result = p.get("result")
    if p["kind"] != "expr" or result is None:
        return str(p["kind"])
    wanted = ("id or point" if result == "place" else f"{result[1:]}'s kind"
              if result.startswith("=") else result)
    return f"expr of {wanted}"


def _param_line(name: str, p: Mapping[str, Any]) -> tuple[str, str]:
    """``speed: float (default 0.3, >= 0)`` and the parameter's description."""
    facts = ["required" if p["required"] else f"default {p['default']!r}"]
    facts += [r for r in (_range(p),) if r]
    return f"{name}: {_kind(p)} ({', '.join(facts)})", p.get("doc") or ""


def _facts(row: Mapping[str, Any]) -> list[str]:
    """A row's lines beside its description: requirements, fields, steps."""
    if row["kind"] == "function":
        return [row["signature"]]
    out = []
    if row.get("requires"):
        out.append(f"requires: {', '.join(row['requires'])}")
    if row["kind"] == "message":
        fields = ", ".join(f"{f}: {k}" for f, k in row["fields"].items())
        out.append(f"fields: {fields or '(none)'}")
        out += [f"{key}: {row[key]}" for key in ("support", "intention", "becomes")
                if key in row]
    return out


def wrapped(head: str, doc: str, indent: str, hang: str, width: int) -> str:
    """``head`` then the whole of ``doc`` (never cut), wrapped to ``width`` at
    word boundaries: paragraphs (blank-line separated) are kept apart, the
    lines within one are joined first (a docstring's own line breaks are not
    the reader's).

    >>> print(wrapped("x: ", "one two\\n   three\\n\\nfour", "  ", "    ", 12))
      x: one two
        three
        four
    """
    paragraphs = _paragraphs(doc) or [""]
    lines = textwrap.wrap(head + paragraphs[0], width, initial_indent=indent,
                          subsequent_indent=hang, break_long_words=False,
                          break_on_hyphens=False) or [indent + head.rstrip()]
    for paragraph in paragraphs[1:]:
        lines += textwrap.wrap(paragraph, width, initial_indent=hang, subsequent_indent=hang,
                               break_long_words=False, break_on_hyphens=False)
    return "\n".join(lines)


def _paragraphs(doc: str) -> list[str]:
    return [" ".join(p.split()) for p in doc.split("\n\n") if p.strip()]


def format_text(rows: Iterable[Mapping[str, Any]], *, width: int = 100,
                source: str | None = None) -> str:
    """The rows for a terminal, section by section, every description whole;
    ``source`` names where the messages were declared."""
    rows = list(rows)
    lines: list[str] = []
    for kind, title in SECTIONS.items():
        section = [r for r in rows if r["kind"] == kind]
        if not section:
            continue
        lines.append(f"{title}{f' ({source})' if kind == 'message' and source else ''}:")
        for row in section:
            lines.append(wrapped(f"{row['name']}: ", row["doc"], "  ", "      ", width))
            lines += [wrapped(fact, "", "      ", "          ", width) for fact in _facts(row)]
            for pname, p in row.get("params", {}).items() if kind != "function" else ():
                head, doc = _param_line(pname, p)
                lines.append(wrapped(head + (" - " if doc else ""), doc, "      ",
                                     "          ", width))
    return "\n".join(lines)


def _cell(text: str) -> str:
    return " ".join(text.split()).replace("|", "\\|") or " "


def format_markdown(rows: Iterable[Mapping[str, Any]], *, source: str) -> str:
    """The rows as the Markdown page ``docs/reference.md``: one heading per
    primitive, its whole description, its parameters (or fields) as a table."""
    rows = list(rows)
    out = ["# Reference: actions, condition functions, locality metrics, messages", "",
           "Everything a behaviour or rule file may name without declaring it, with its "
           "whole description: the actions LLBs bind (section 2 of "
           "[authoring.md](authoring.md)), the functions conditions call (section 4), the "
           f"locality metrics of `focus:`, and the message kinds declared in `{source}`. "
           f"Generated by `{_REGENERATE}` (the built-ins, no installed plugin); "
           "`tests/test_reference.py` checks that this page is that command's output. "
           "`mapfocus primitives` prints the same, with the installed plugins', and "
           "`mapfocus primitives RULES.yaml` the messages those files declare.", ""]
    out.append(" · ".join(f"[{title.capitalize()}](#{title.replace(' ', '-')})"
                          for kind, title in SECTIONS.items()
                          if any(r["kind"] == kind for r in rows)))
    for kind, title in SECTIONS.items():
        section = [r for r in rows if r["kind"] == kind]
        if not section:
            continue
        out += ["", f"## {title.capitalize()}"]
        for row in section:
            out += ["", f"### `{row['name']}`", ""]
            out += [p + "\n" for p in _paragraphs(row["doc"])] or ["(no description)\n"]
            if kind == "function":
                out.append(f"`{row['signature']}`\n")
            elif kind == "message":
                out += ["| field | kind |", "| --- | --- |"]
                out += [f"| `{f}` | {k} |" for f, k in row["fields"].items()] or ["| (none) | |"]
                out += [""] + [f"- {key}: {_cell(row[key])}" for key in
                               ("support", "intention", "becomes") if key in row]
            else:
                if row.get("requires"):
                    out.append(f"Requires: {', '.join(row['requires'])}.\n")
                if row["params"]:
                    out += ["| parameter | kind | default | range | description |",
                            "| --- | --- | --- | --- | --- |"]
                    for pname, p in row["params"].items():
                        default = "required" if p["required"] else f"`{p['default']!r}`"
                        out.append(f"| `{pname}` | {_kind(p)} | {default} | "
                                   f"{_cell(_range(p))} | {_cell(p.get('doc') or '')} |")
                else:
                    out.append("No parameters.")
    lines: list[str] = []
    for line in "\n".join(out).splitlines():
        line = line.rstrip()
        if line or (lines and lines[-1]):  # one blank line between blocks, never two
            lines.append(line)
    return "\n".join(lines).rstrip() + "\n"
