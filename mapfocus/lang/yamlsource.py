"""The one YAML loader of mapfocus: safe, bounded, and precise about positions.

Every YAML file the project reads goes through :func:`load_yaml`. It returns a
small tree of nodes (:class:`ScalarNode`, :class:`SeqNode`, :class:`MapNode`)
that remember where they started in the file, so that later checks (see
:mod:`mapfocus.lang.schema`) can point at the exact line and column of a problem::

    >>> from mapfocus.diagnostics import Diagnostics
    >>> sink = Diagnostics()
    >>> root = load_yaml("robot.yaml", text="name: scout\\nspeed: 1.5\\n", diagnostics=sink)
    >>> speed = root.get("speed")
    >>> speed.value, speed.tag, str(speed.mark)
    (1.5, 'tag:yaml.org,2002:float', 'robot.yaml:2:8')
    >>> to_python(root)
    {'name': 'scout', 'speed': 1.5}

A scalar also keeps its exact source text (:class:`SourceSpan`), so that a
check can place a problem *inside* a value -- a condition's typo behind an
escaped quote, on the second line of a block scalar -- without reading the
file again, and exactly as well when the text came from a string::

    >>> when = load_yaml_text(r'when: "kind == \\"help\\""').get("when")
    >>> when.value, when.span.text, str(when.span.mark)
    ('kind == "help"', '"kind == \\\\"help\\\\""', '<string>:1:7')

Bad input never raises: every problem becomes a
:class:`~mapfocus.diagnostics.Diagnostic` and the function returns ``None``::

    >>> load_yaml("bad.yaml", text="speed: yes\\nspeed: 2\\n", diagnostics=sink) is None
    True
    >>> for d in sink.items:
    ...     print(d.format())  # doctest: +NORMALIZE_WHITESPACE
    bad.yaml:1:8: error[yaml-ambiguous-bool]: 'yes' is read as the boolean true by YAML 1.1;
        write true or false, or quote it if you mean the string
    bad.yaml:2:1: error[yaml-duplicate-key]: duplicate key 'speed' (first defined on line 1)

Why not ``yaml.safe_load``?
    PyYAML's composer is recursive (a few thousand nested brackets end in
    ``RecursionError``), expands aliases without bound ("billion laughs"),
    silently keeps the last of two duplicate keys, and reads ``on``/``no`` as
    booleans. This module keeps PyYAML's *parser* (a non-recursive state machine
    fed by a scanner) and its scalar *resolution* (``Resolver`` +
    ``SafeConstructor``), but builds the tree with its own composer that uses an
    explicit stack and checks the :class:`Limits` as it goes.

Differences from ``yaml.safe_load`` (all deliberate):
    * Timestamps (``2024-01-31``) stay strings; ``<<`` and ``=`` as values are
      the strings ``'<<'`` and ``'='`` (PyYAML cannot construct them at all).
    * Explicit tags are limited to ``!!str !!int !!float !!bool !!null !!seq
      !!map``; anchors may not be redefined and an alias may not point into the
      node that contains it (no recursive structures).
    * ``y`` and ``n`` stay strings, as they do in PyYAML's resolver; an
      explicitly tagged ``!!bool yes`` is accepted, since the tag shows intent.
    * Numbers are those of the YAML 1.2 core schema (:func:`core_number`):
      ``1e3``, ``2.5E1``, ``.inf`` and ``.nan`` are floats, ``0x10`` and ``0o17``
      ints, while ``1_000``, ``0b101``, ``017`` and sexagesimal ``1:30`` (YAML
      1.1 numbers) are strings; ``!!int``/``!!float`` accept the same forms.

Error codes
    ===================== ========================================================
    code                  meaning
    ===================== ========================================================
    file-unreadable       the file does not exist or cannot be read
    yaml-too-large        the input has more than ``Limits.max_bytes`` bytes
    yaml-not-text         not UTF-8, holds NUL bytes, or holds control characters
    yaml-empty            no document at all (empty, or only comments)
    yaml-multi-doc        a second document (``---``) follows the first
    yaml-syntax           PyYAML's scanner or parser rejected the text
    yaml-depth            collections nest deeper than ``Limits.max_depth``
    yaml-node-limit       more than ``Limits.max_nodes`` nodes, aliases expanded
    yaml-alias-limit      more than ``Limits.max_aliases`` aliases (``*name``)
    yaml-alias            an alias to an undefined anchor, or to its own ancestor
    yaml-anchor           an anchor (``&name``) defined twice
    yaml-scalar-too-long  a scalar longer than ``Limits.max_scalar_len``
    yaml-tag              an explicit tag outside the seven standard ones
    yaml-tag-value        a value that does not fit its explicit tag (``!!int x``)
    yaml-duplicate-key    a mapping key that appeared before in the same mapping
    yaml-ambiguous-bool   a plain ``yes/no/on/off`` (YAML 1.1 reads it as a bool)
    yaml-key-type         a mapping key that is not a string
    yaml-merge-key        a ``<<`` merge key (not supported)
    ===================== ========================================================

The codes down to ``yaml-alias-limit`` stop loading at once; the others are
collected as the composer goes on, so one run reports, say, every duplicate key
and every ambiguous boolean of a file.
"""

from __future__ import annotations

import math
import os
import re
import string
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Final, TypeAlias

import yaml
import yaml.nodes
from yaml.constructor import SafeConstructor
from yaml.reader import ReaderError
from yaml.resolver import Resolver

from mapfocus.diagnostics import Diagnostics, Mark
from mapfocus.errors import ConfigError

__all__ = [
    "DEFAULT_LIMITS",
    "Limits",
    "MapNode",
    "Node",
    "PlainValue",
    "Scalar",
    "ScalarNode",
    "SeqNode",
    "SourceSpan",
    "core_number",
    "load_yaml",
    "load_yaml_text",
    "to_python",
]

#: The Python values a scalar can resolve to.
Scalar: TypeAlias = str | int | float | bool | None

_YAML_NS: Final = "tag:yaml.org,2002:"
STR_TAG: Final = _YAML_NS + "str"
INT_TAG: Final = _YAML_NS + "int"
FLOAT_TAG: Final = _YAML_NS + "float"
BOOL_TAG: Final = _YAML_NS + "bool"
NULL_TAG: Final = _YAML_NS + "null"
SEQ_TAG: Final = _YAML_NS + "seq"
MAP_TAG: Final = _YAML_NS + "map"
_MERGE_TAG: Final = _YAML_NS + "merge"

_ScalarMaker: TypeAlias = Callable[[SafeConstructor, yaml.nodes.ScalarNode], Scalar]

# Numbers follow the YAML 1.2 core schema (section 10.3.2 of the 1.2.2 spec),
# not PyYAML's YAML 1.1 resolver: ``1e3`` is a float (1.1 wants a dot), while
# ``1_000``, ``0b101``, sexagesimal ``1:30`` and ``017`` (octal 15 to YAML 1.1,
# 17 to 1.2: ambiguous, so neither) are strings, which a check expecting a
# number reports at their position. Null and booleans stay PyYAML's, so that
# a plain ``yes`` or ``on`` is still caught as an ambiguous boolean.
_CORE_INT: Final = re.compile(r"[-+]?(?:0|[1-9][0-9]*)|0o[0-7]+|0x[0-9a-fA-F]+")
_CORE_FLOAT: Final = re.compile(
    r"[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
    r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN)")
# ``017`` matches the float pattern (digits, no dot), yet is neither number.
_LEADING_ZERO_INT: Final = re.compile(r"[-+]?0[0-9]+")


def core_number(text: str) -> int | float | None:
    """``text`` as a YAML 1.2 core-schema number, or None if it is not one.

    >>> [core_number(t) for t in ("1e3", "-1.5e-3", "0x10", "0o17", "-.inf", "7")]
    [1000.0, -0.0015, 16, 15, -inf, 7]
    >>> [core_number(t) for t in ("1_000", "0b101", "1:30", "017", "0x", "1e", "")]
    [None, None, None, None, None, None, None]
    """
    if _CORE_INT.fullmatch(text):
        return int(text, 16) if text.startswith("0x") else int(text, 8) \
            if text.startswith("0o") else int(text)
    if not _CORE_FLOAT.fullmatch(text) or _LEADING_ZERO_INT.fullmatch(text):
        return None
    if text.lstrip("+-").lower() == ".inf":
        return -math.inf if text.startswith("-") else math.inf
    return math.nan if text.lower() == ".nan" else float(text)



def _make_core_int(_: SafeConstructor, node: yaml.nodes.ScalarNode) -> Scalar:
    value = core_number(str(node.value))
    if not isinstance(value, int):
        raise ValueError(f"not a YAML 1.2 integer: {node.value!r}")
    return value


def _make_core_float(_: SafeConstructor, node: yaml.nodes.ScalarNode) -> Scalar:
    value = core_number(str(node.value))
    if value is None or not _CORE_FLOAT.fullmatch(str(node.value)):
        raise ValueError(f"not a YAML 1.2 float: {node.value!r}")
    return float(value)


_SCALAR_MAKERS: Final[dict[str, _ScalarMaker]] = {
    STR_TAG: SafeConstructor.construct_yaml_str,
    INT_TAG: _make_core_int,
    FLOAT_TAG: _make_core_float,
    BOOL_TAG: SafeConstructor.construct_yaml_bool,
    NULL_TAG: SafeConstructor.construct_yaml_null,
}

_ALLOWED_TAGS_HINT: Final = "allowed tags: !!str, !!int, !!float, !!bool, !!null, !!seq, !!map"
_BOOL_HINT: Final = "write true or false, or quote it if you mean the string"
_UTF8_BOM: Final = b"\xef\xbb\xbf"
# PyYAML's line breaks ('\r\n' is one); str.splitlines() splits on the same
# ones in any text PyYAML's reader accepts (it refuses \v, \f and \x1c-\x1e).
_BREAKS: Final = "\r\n\x85\u2028\u2029"
_ANCHOR_CHARS: Final = frozenset(string.ascii_letters + string.digits + "-_")


@dataclass(frozen=True, slots=True)
class Limits:
    """Bounds that keep a hostile or broken file from exhausting the process.

    Each bound has its own error code (see the module docstring), so a user
    learns which one the file hit:

    >>> Limits().max_depth
    64
    >>> Limits(max_nodes=10).max_nodes
    10
    """

    #: Largest input accepted, in bytes of UTF-8 (``yaml-too-large``).
    max_bytes: int = 1 << 20
    #: Deepest nesting of sequences and mappings (``yaml-depth``).
    max_depth: int = 64
    #: Most nodes in the tree, counting each alias as the size of its target
    #: (``yaml-node-limit``); this is what stops a "billion laughs" file.
    max_nodes: int = 100_000
    #: Most alias uses (``*name``) in one file (``yaml-alias-limit``).
    max_aliases: int = 100
    #: Longest scalar, in characters (``yaml-scalar-too-long``).
    max_scalar_len: int = 65_536


#: The limits :func:`load_yaml` uses unless told otherwise.
DEFAULT_LIMITS: Final = Limits()


@dataclass(frozen=True, slots=True)
class SourceSpan:
    """A scalar exactly as its source holds it, and where.

    ``text`` is the scalar as written: with its quotes and escapes, or a
    block scalar's indicator line and content lines, indentation included;
    the anchor and tag that may precede it are not part of it. ``mark`` is
    the position of its first character (the node's own mark is where its
    anchor or tag starts, when it has one). ``indent`` is the indentation
    of a block scalar's content -- the spaces YAML strips from each line --
    and None for other styles and for an empty block.

    >>> text = "key: &k |\\n    first\\n      more\\n"
    >>> span = load_yaml_text(text, "a.yaml").get("key").span
    >>> str(span.mark), span.indent, span.text.splitlines()
    ('a.yaml:1:9', 4, ['|', '    first', '      more'])
    """

    mark: Mark
    text: str
    indent: int | None = None


@dataclass(frozen=True, slots=True)
class ScalarNode:
    """A scalar with its resolved Python ``value``, full ``tag`` and ``style``.

    ``style`` is ``None`` for a plain scalar, else the indicator that
    introduced it: ``'`` or ``"`` for quoted, ``|`` or ``>`` for block scalars.
    That is how a check can tell ``1`` (an int) from ``'1'`` (a string).
    ``span`` is its exact source text (None for a node not read from YAML
    text); it takes no part in comparing nodes.

    >>> ScalarNode(Mark("a.yaml"), 3, INT_TAG).value
    3
    """

    mark: Mark
    value: Scalar
    tag: str = STR_TAG
    style: str | None = None
    span: SourceSpan | None = field(default=None, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class SeqNode:
    """A sequence; ``items`` are nodes (an alias shares its target's object).

    >>> seq = SeqNode(Mark("a.yaml"), (ScalarNode(Mark("a.yaml", 1, 3), "x"),))
    >>> len(seq.items)
    1
    """

    mark: Mark
    items: tuple[Node, ...] = ()


@dataclass(frozen=True, slots=True)
class MapNode:
    """A mapping whose keys are string scalars, in file order.

    The helpers look keys up by their string value:

    >>> m = load_yaml_text("radius: 2\\nfov: 90\\n")
    >>> m.keys(), "fov" in m, m.get("ttl") is None
    (['radius', 'fov'], True, True)
    >>> m.key_node("fov").mark.line
    2
    """

    mark: Mark
    entries: tuple[tuple[ScalarNode, Node], ...] = ()
    # A key -> entry position index; built once since frozen nodes never change.
    _index: dict[str, int] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        index: dict[str, int] = {}
        for pos, (key, _) in enumerate(self.entries):
            if isinstance(key.value, str):
                index.setdefault(key.value, pos)
        object.__setattr__(self, "_index", index)

    def get(self, key: str) -> Node | None:
        """The value node of ``key``, or None if the mapping lacks it."""
        pos = self._index.get(key)
        return None if pos is None else self.entries[pos][1]

    def key_node(self, key: str) -> ScalarNode | None:
        """The key's own node (for pointing at the key rather than its value)."""
        pos = self._index.get(key)
        return None if pos is None else self.entries[pos][0]

    def keys(self) -> list[str]:
        """The string keys in file order."""
        return list(self._index)

    def items(self) -> list[tuple[str, Node]]:
        """``(key, value node)`` pairs in file order."""
        return [(key, self.entries[pos][1]) for key, pos in self._index.items()]

    def __contains__(self, key: object) -> bool:
        return key in self._index

    def __len__(self) -> int:
        return len(self.entries)


#: Any node of the tree.
Node: TypeAlias = ScalarNode | SeqNode | MapNode

#: What :func:`to_python` returns: nested dicts, lists and scalars.
PlainValue: TypeAlias = Scalar | list["PlainValue"] | dict[str, "PlainValue"]


def to_python(node: Node) -> PlainValue:
    """Plain dicts, lists and scalars, like ``yaml.safe_load`` would give.

    It recurses, which is safe on trees from :func:`load_yaml` because their
    depth is bounded by ``Limits.max_depth``.

    >>> to_python(load_yaml_text("a: [1, two, {b: null}]"))
    {'a': [1, 'two', {'b': None}]}
    """
    if isinstance(node, ScalarNode):
        return node.value
    if isinstance(node, SeqNode):
        return [to_python(item) for item in node.items]
    return {str(key.value): to_python(value) for key, value in node.entries}


def load_yaml(
    source: str | os.PathLike[str],
    *,
    text: str | bytes | None = None,
    limits: Limits = DEFAULT_LIMITS,
    diagnostics: Diagnostics,
    keep_whole: bool = False,
) -> Node | None:
    """Load the single YAML document of ``source`` into a tree of nodes.

    ``source`` is read from disk unless ``text`` is given; then it is only the
    path shown in diagnostics. On any error this returns ``None`` after adding
    every problem it found to ``diagnostics``, unless ``keep_whole``: then an
    error that leaves the tree whole (an ambiguous boolean *value*, ``speed:
    yes``, kept as the boolean YAML 1.1 reads) is reported and the tree is
    returned all the same, so that a checker goes on and reports the rest of
    the file in the same run instead of this one error masking every other;
    such a caller must treat errors in ``diagnostics`` as a failed load.

    >>> sink = Diagnostics()
    >>> load_yaml("deep.yaml", text="[" * 5000, diagnostics=sink) is None
    True
    >>> print(sink.items[0].format())
    deep.yaml:1:65: error[yaml-depth]: collections nest deeper than 64 levels
    """
    path = os.fspath(source)
    loader = _Loader(path, limits, diagnostics, keep_whole)
    raw = text if text is not None else loader.read()
    if raw is None:
        return None
    decoded = loader.decode(raw)
    if decoded is None:
        return None
    return loader.compose(decoded)


def load_yaml_text(
    text: str | bytes, name: str = "<string>", *, limits: Limits = DEFAULT_LIMITS
) -> Node:
    """Load ``text`` or raise :class:`~mapfocus.errors.ConfigError` listing every problem.

    Handy in tests and for built-in documents that are expected to be valid.

    >>> load_yaml_text("a: 1").get("a").value
    1
    >>> try:
    ...     load_yaml_text("a: 1\\na: 2", name="x.yaml")
    ... except ConfigError as exc:
    ...     print(exc.diagnostics[0].code, exc.diagnostics[0].mark)
    yaml-duplicate-key x.yaml:2:1
    """
    sink = Diagnostics()
    node = load_yaml(name, text=text, limits=limits, diagnostics=sink)
    if node is None:
        raise ConfigError(sink.items)
    return node


class _AbortError(Exception):
    """Raised inside the loader after a fatal diagnostic, to unwind at once."""


@dataclass(slots=True)
class _Frame:
    """A collection under construction on the composer's explicit stack."""

    mark: Mark
    is_map: bool
    anchor: str | None
    nodes_before: int
    height: int = 0  # tallest child, in collection levels
    items: list[Node] = field(default_factory=list)
    entries: list[tuple[ScalarNode, Node]] = field(default_factory=list)
    awaiting_value: bool = False
    # None while awaiting a value means the key was rejected: drop the value.
    key: ScalarNode | None = None
    first_line: dict[str, int] = field(default_factory=dict)


@dataclass(frozen=True, slots=True)
class _Anchor:
    node: Node
    size: int  # nodes in the expanded subtree
    height: int
    line: int


class _Loader:
    """State of one :func:`load_yaml` call: reading, decoding and composing."""

    def __init__(self, path: str, limits: Limits, sink: Diagnostics,
                 keep_whole: bool = False) -> None:
        self.path = path
        self.limits = limits
        self.sink = sink
        self.keep_whole = keep_whole
        self.failed = False
        self.stack: list[_Frame] = []
        self.root: Node | None = None
        self.documents = 0
        self.nodes = 0
        self.aliases = 0
        self.anchors: dict[str, _Anchor] = {}
        self.open_anchors: dict[str, int] = {}  # anchor -> line, collection not closed yet
        self.resolver = Resolver()
        self.constructor = SafeConstructor()
        self.text = ""  # the decoded text being composed, for the scalars' spans

    # -- reporting -------------------------------------------------------

    def mark(self, line0: int = 0, col0: int = 0) -> Mark:
        """A 1-based :class:`Mark` from PyYAML's 0-based line and column."""
        return Mark(self.path, line0 + 1, col0 + 1)

    def event_mark(self, event: yaml.Event) -> Mark:
        start = event.start_mark
        return self.mark() if start is None else self.mark(start.line, start.column)

    def error(self, mark: Mark, code: str, message: str, hint: str | None = None, *,
              complete: bool = False) -> None:
        """Record an error; ``complete``: the tree is whole all the same (an
        ambiguous boolean value), so with ``keep_whole`` it is still returned."""
        if not (complete and self.keep_whole):
            self.failed = True
        self.sink.error(mark, code, message, hint=hint)

    def fatal(self, mark: Mark, code: str, message: str, hint: str | None = None) -> _AbortError:
        """Record an error that ends loading; the caller raises the result."""
        self.error(mark, code, message, hint)
        return _AbortError()

    # -- bytes to text ---------------------------------------------------

    def read(self) -> bytes | None:
        """The file's bytes, reading at most one byte past the size limit.

        A named pipe nobody writes to would block ``open()`` for ever: it
        is opened without blocking, then read as usual, so a pipe with a
        writer (``mapfocus run <(make-scenario)``) is read whole and one
        without is an empty file (``yaml-empty``), not a hang.
        """
        try:
            fd = os.open(self.path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
            if hasattr(os, "set_blocking"):
                os.set_blocking(fd, True)
            with os.fdopen(fd, "rb") as stream:
                return stream.read(self.limits.max_bytes + 1)
        except OSError as exc:
            reason = exc.strerror or str(exc)
            self.error(self.mark(), "file-unreadable", f"cannot read file: {reason}")
            return None
        except ValueError:  # open() refuses a path holding a NUL byte
            self.error(self.mark(), "file-unreadable", "cannot read file: its path holds a "
                       "NUL byte")
            return None

    def decode(self, raw: str | bytes) -> str | None:
        """Check size and text-ness before PyYAML sees the input."""
        size = len(raw.encode("utf-8", "surrogatepass")) if isinstance(raw, str) else len(raw)
        if size > self.limits.max_bytes:
            limit = self.limits.max_bytes
            self.error(self.mark(), "yaml-too-large", f"file is larger than {limit} bytes")
            return None
        if isinstance(raw, bytes):
            return self._decode_bytes(raw)
        return self._check_text(raw.removeprefix("\ufeff"))

    def _decode_bytes(self, raw: bytes) -> str | None:
        try:
            text = raw.removeprefix(_UTF8_BOM).decode("utf-8")
        except UnicodeDecodeError:
            self.error(self.mark(), "yaml-not-text", "file is not UTF-8 text (binary?)")
            return None
        return self._check_text(text)

    def _check_text(self, text: str) -> str | None:
        # UTF-8 happily encodes NUL, but no text file holds one.
        if "\x00" in text:
            message = "file holds NUL bytes, so it is not text (binary?)"
            self.error(self.mark(), "yaml-not-text", message)
            return None
        return text

    # -- composing -------------------------------------------------------

    def compose(self, text: str) -> Node | None:
        """Feed PyYAML's events to the handlers; map its exceptions to diagnostics."""
        self.text = text
        try:
            self._run_parser(text)
        except _AbortError:
            return None
        except ReaderError as exc:
            self._report_reader_error(exc, text)
        except yaml.MarkedYAMLError as exc:
            self._report_marked_error(exc)
        except yaml.YAMLError as exc:
            self.error(self.mark(), "yaml-syntax", str(exc))
        return None if self.failed else self.root

    def _run_parser(self, text: str) -> None:
        parser = yaml.SafeLoader(text)
        try:
            while True:
                event = _next_event(parser)
                if isinstance(event, yaml.StreamEndEvent):
                    break
                self._handle(event)
        finally:
            parser.dispose()
        if self.documents == 0:
            self.error(self.mark(), "yaml-empty", "file holds no YAML document")

    def _handle(self, event: yaml.Event) -> None:
        if isinstance(event, yaml.ScalarEvent):
            self._on_scalar(event)
        elif isinstance(event, yaml.AliasEvent):
            self._on_alias(event)
        elif isinstance(event, yaml.SequenceStartEvent | yaml.MappingStartEvent):
            self._on_start(event)
        elif isinstance(event, yaml.CollectionEndEvent):
            self._on_end()
        elif isinstance(event, yaml.DocumentStartEvent):
            self._on_document(event)

    def _on_document(self, event: yaml.DocumentStartEvent) -> None:
        self.documents += 1
        if self.documents > 1:
            raise self.fatal(
                self.event_mark(event),
                "yaml-multi-doc",
                "file holds more than one YAML document",
                hint="mapfocus reads one document per file; remove the '---' or split the file",
            )

    def _on_scalar(self, event: yaml.ScalarEvent) -> None:
        mark = self.event_mark(event)
        node, ambiguous = self._make_scalar(event, mark)
        self._count(1, mark)
        self._define_anchor(event.anchor, node, size=1, height=0)
        key_ok = not ambiguous
        if ambiguous and self._expects_key():
            self.failed = True  # the key is left out: the tree is not whole
        if key_ok and self._expects_key():
            key_ok = self._check_scalar_key(node, event)
        self._attach(node, 0, key_ok)

    def _on_alias(self, event: yaml.AliasEvent) -> None:
        mark = self.event_mark(event)
        self.aliases += 1
        if self.aliases > self.limits.max_aliases:
            limit = self.limits.max_aliases
            raise self.fatal(mark, "yaml-alias-limit", f"file uses more than {limit} aliases")
        target = self._resolve_alias(str(event.anchor), mark)
        if target is None:
            self._attach(ScalarNode(mark, None, NULL_TAG), 0, key_ok=False)
            return
        self._count(target.size, mark)
        self._check_depth(len(self.stack) + target.height, mark)
        key_ok = not self._expects_key() or self._check_node_key(target.node, mark)
        self._attach(target.node, target.height, key_ok)

    def _on_start(self, event: yaml.SequenceStartEvent | yaml.MappingStartEvent) -> None:
        mark = self.event_mark(event)
        is_map = isinstance(event, yaml.MappingStartEvent)
        self._check_collection_tag(event.tag, is_map, mark)
        self._check_depth(len(self.stack) + 1, mark)
        frame = _Frame(mark, is_map, event.anchor, nodes_before=self.nodes)
        self._count(1, mark)
        if event.anchor is not None:
            self._check_anchor_unique(event.anchor, mark)
            self.open_anchors[event.anchor] = mark.line
        self.stack.append(frame)

    def _on_end(self) -> None:
        frame = self.stack.pop()
        node: Node
        if frame.is_map:
            node = MapNode(frame.mark, tuple(frame.entries))
        else:
            node = SeqNode(frame.mark, tuple(frame.items))
        height = frame.height + 1
        if frame.anchor is not None:
            del self.open_anchors[frame.anchor]
            self._define_anchor(frame.anchor, node, self.nodes - frame.nodes_before, height)
        key_ok = not self._expects_key() or self._check_node_key(node, frame.mark)
        self._attach(node, height, key_ok)

    def _attach(self, node: Node, height: int, key_ok: bool = True) -> None:
        """Hang a finished node on the collection being built (or make it root)."""
        if not self.stack:
            self.root = node
            return
        top = self.stack[-1]
        top.height = max(top.height, height)
        if not top.is_map:
            top.items.append(node)
        elif not top.awaiting_value:
            top.awaiting_value = True
            top.key = None
            if key_ok and isinstance(node, ScalarNode):
                top.key = self._unique_key(top, node)
        else:
            if top.key is not None:
                top.entries.append((top.key, node))
            top.awaiting_value = False
            top.key = None

    def _expects_key(self) -> bool:
        return bool(self.stack) and self.stack[-1].is_map and not self.stack[-1].awaiting_value

    # -- scalars ---------------------------------------------------------

    def _make_scalar(self, event: yaml.ScalarEvent, mark: Mark) -> tuple[ScalarNode, bool]:
        """The node for ``event`` and whether it is an ambiguous YAML 1.1 bool."""
        raw = event.value
        if len(raw) > self.limits.max_scalar_len:
            limit = self.limits.max_scalar_len
            self.error(mark, "yaml-scalar-too-long", f"scalar is longer than {limit} characters")
        span = self._span(event)
        if event.tag is not None and event.tag != "!":
            return self._make_tagged_scalar(event, mark, span), False
        # PyYAML treats the non-specific tag "!" like no tag at all.
        tag = self._resolve(event)
        if tag not in _SCALAR_MAKERS:
            # timestamp, merge ("<<") and value ("=") are kept as text.
            return ScalarNode(mark, raw, STR_TAG, event.style, span), False
        node = ScalarNode(mark, self._construct(tag, event), tag, event.style, span)
        ambiguous = tag == BOOL_TAG and raw.lower() not in ("true", "false")
        if ambiguous:
            self.error(
                mark,
                "yaml-ambiguous-bool",
                f"'{raw}' is read as the boolean {str(node.value).lower()} by YAML 1.1",
                hint=_BOOL_HINT,
                # As a value it is kept (as the boolean): the rest of the file is
                # still checked, instead of this one error masking every other.
                complete=True,
            )
        return node, ambiguous

    def _make_tagged_scalar(
        self, event: yaml.ScalarEvent, mark: Mark, span: SourceSpan | None
    ) -> ScalarNode:
        tag = str(event.tag)
        if tag not in _SCALAR_MAKERS:
            self._report_bad_tag(tag, "a scalar", mark)
            return ScalarNode(mark, event.value, STR_TAG, event.style, span)
        try:
            value = self._construct(tag, event)
        except (ValueError, KeyError, IndexError, TypeError):
            self.error(
                mark,
                "yaml-tag-value",
                f"'{event.value}' is not a valid {_short_tag(tag)} value",
            )
            return ScalarNode(mark, event.value, STR_TAG, event.style, span)
        return ScalarNode(mark, value, tag, event.style, span)

    def _span(self, event: yaml.ScalarEvent) -> SourceSpan | None:
        """The scalar's exact source text, from PyYAML's marks into the text.

        The start mark includes the scalar's properties (anchor, tag); the
        span starts after them, at the scalar's own first character.
        """
        start, end = event.start_mark, event.end_mark
        if start is None or end is None:  # pragma: no cover - PyYAML always marks scalars
            return None
        text = self.text[start.index: end.index]
        line, col = start.line, start.column
        if event.anchor is not None or event.tag is not None:
            skip = _skip_properties(text)
            line, col = _advance(line, col, text[:skip])
            text = text[skip:]
        indent = _content_indent(text, event.value) if event.style in ("|", ">") else None
        return SourceSpan(self.mark(line, col), text, indent)

    def _resolve(self, event: yaml.ScalarEvent) -> str:
        """The tag PyYAML's resolver gives an untagged scalar (plain or quoted)."""
        kind = yaml.nodes.ScalarNode
        tag = str(self.resolver.resolve(kind, event.value, event.implicit))  # type: ignore[no-untyped-call]
        if event.implicit[0] and tag in (STR_TAG, INT_TAG, FLOAT_TAG):
            # A plain scalar's number-ness is YAML 1.2's (see core_number).
            number = core_number(event.value)
            return STR_TAG if number is None else INT_TAG if isinstance(number, int) \
                else FLOAT_TAG
        return tag

    def _construct(self, tag: str, event: yaml.ScalarEvent) -> Scalar:
        pynode = yaml.nodes.ScalarNode(tag, event.value, style=event.style)
        return _SCALAR_MAKERS[tag](self.constructor, pynode)

    def _check_collection_tag(self, tag: str | None, is_map: bool, mark: Mark) -> None:
        expected = MAP_TAG if is_map else SEQ_TAG
        if tag is not None and tag not in ("!", expected):
            self._report_bad_tag(tag, "a mapping" if is_map else "a sequence", mark)

    def _report_bad_tag(self, tag: str, what: str, mark: Mark) -> None:
        short = _short_tag(tag)
        if short.startswith("!!python/"):
            message = f"tag {short} is not allowed: mapfocus never builds Python objects from YAML"
        elif tag.removeprefix(_YAML_NS) in ("str", "int", "float", "bool", "null", "seq", "map"):
            message = f"tag {short} cannot be used on {what}"
        else:
            message = f"tag {short} is not supported"
        self.error(mark, "yaml-tag", message, hint=_ALLOWED_TAGS_HINT)

    # -- keys ------------------------------------------------------------

    def _check_scalar_key(self, node: ScalarNode, event: yaml.ScalarEvent) -> bool:
        """Keys must be strings; ``<<`` would be a merge, which we refuse."""
        if event.tag in (None, "!") and self._resolve(event) == _MERGE_TAG:
            self.error(
                node.mark,
                "yaml-merge-key",
                "merge keys ('<<') are not supported",
                hint="write the keys out in full, or quote '<<' if you mean the string",
            )
            return False
        if isinstance(node.value, str):
            return True
        self.error(
            node.mark,
            "yaml-key-type",
            f"mapping keys must be strings, got {_describe_scalar(node.value)}",
            hint=f"quote the key if you mean the string: '\"{event.value}\": ...'",
        )
        return False

    def _check_node_key(self, node: Node, mark: Mark) -> bool:
        """Key check for keys that are collections or aliases."""
        if isinstance(node, ScalarNode) and isinstance(node.value, str):
            return True
        got = _describe_scalar(node.value) if isinstance(node, ScalarNode) else _kind(node)
        self.error(mark, "yaml-key-type", f"mapping keys must be strings, got {got}")
        return False

    def _unique_key(self, frame: _Frame, node: ScalarNode) -> ScalarNode | None:
        """``node`` as the frame's next key, or None (reported) if it repeats."""
        key = str(node.value)  # the key checks let only strings through
        first = frame.first_line.get(key)
        if first is not None:
            self.error(
                node.mark,
                "yaml-duplicate-key",
                f"duplicate key '{key}' (first defined on line {first})",
            )
            return None
        frame.first_line[key] = node.mark.line
        return node

    # -- anchors, aliases and limits --------------------------------------

    def _define_anchor(self, name: str | None, node: Node, size: int, height: int) -> None:
        if name is None:
            return
        if isinstance(node, ScalarNode):
            # Collections were checked at their start, while still open.
            self._check_anchor_unique(name, node.mark)
        self.anchors[name] = _Anchor(node, size, height, node.mark.line)

    def _check_anchor_unique(self, name: str, mark: Mark) -> None:
        previous = self.anchors.get(name)
        line = previous.line if previous is not None else self.open_anchors.get(name)
        if line is not None:
            message = f"anchor &{name} is defined twice (first on line {line})"
            self.error(mark, "yaml-anchor", message)

    def _resolve_alias(self, name: str, mark: Mark) -> _Anchor | None:
        if name in self.open_anchors:
            self.error(
                mark,
                "yaml-alias",
                f"alias *{name} points into the node that contains it (recursive data)",
            )
            return None
        target = self.anchors.get(name)
        if target is None:
            self.error(mark, "yaml-alias", f"alias *{name} refers to no anchor defined before it")
        return target

    def _count(self, size: int, mark: Mark) -> None:
        self.nodes += size
        if self.nodes > self.limits.max_nodes:
            raise self.fatal(
                mark,
                "yaml-node-limit",
                f"document has more than {self.limits.max_nodes} nodes "
                "(an alias counts as the size of what it refers to)",
            )

    def _check_depth(self, depth: int, mark: Mark) -> None:
        if depth > self.limits.max_depth:
            raise self.fatal(
                mark, "yaml-depth", f"collections nest deeper than {self.limits.max_depth} levels"
            )

    # -- PyYAML exceptions -------------------------------------------------

    def _report_marked_error(self, exc: yaml.MarkedYAMLError) -> None:
        where = exc.problem_mark or exc.context_mark
        mark = self.mark() if where is None else self.mark(where.line, where.column)
        message = exc.problem or exc.context or "invalid YAML"
        if exc.problem and exc.context and exc.context_mark is not None:
            start = exc.context_mark
            message += f" ({exc.context} started at {start.line + 1}:{start.column + 1})"
        hint = None
        if "'\\t'" in message:
            hint = "indent with spaces: YAML forbids tabs in indentation"
        self.error(mark, "yaml-syntax", message, hint)

    def _report_reader_error(self, exc: ReaderError, text: str) -> None:
        position = int(exc.position)
        line = text.count("\n", 0, position)
        col = position - (text.rfind("\n", 0, position) + 1)
        self.error(
            self.mark(line, col),
            "yaml-not-text",
            f"special character #x{int(exc.character):04x} is not allowed in YAML text",
        )


def _skip_properties(text: str) -> int:
    """Where a scalar's own text starts in ``text``, which starts with its
    properties: past the anchor (``&name``; PyYAML allows only letters,
    digits, ``-`` and ``_``), the tag (up to a space or line break) and the
    blanks and comments after each.

    >>> _skip_properties("&a !!str  # why\\n  'x'")
    18
    """
    i, n = 0, len(text)
    while i < n and text[i] in "&!":
        i += 1
        if text[i - 1] == "&":
            while i < n and text[i] in _ANCHOR_CHARS:
                i += 1
        else:
            while i < n and text[i] != " " and text[i] not in _BREAKS:
                i += 1
        while i < n and (text[i] in " \t" or text[i] in _BREAKS or text[i] == "#"):
            if text[i] == "#":  # a comment (a '#' here always follows a blank)
                while i < n and text[i] not in _BREAKS:
                    i += 1
            else:
                i += 1
    return i


def _advance(line: int, col: int, chunk: str) -> tuple[int, int]:
    """PyYAML's 0-based line and column after reading ``chunk`` from ``(line, col)``."""
    parts = chunk.splitlines(keepends=True)
    if not parts:
        return line, col
    breaks = len(parts) if parts[-1][-1:] in _BREAKS else len(parts) - 1
    if breaks == 0:
        return line, col + len(chunk)
    return line + breaks, 0 if breaks == len(parts) else len(parts[-1])


def _content_indent(text: str, value: str) -> int | None:
    """The indentation of a block scalar's content, from its source ``text``
    and its ``value``: the first content line less whatever indentation the
    value kept of it (a first line more indented than the content, under an
    explicit indentation indicator such as ``|2``). None for an empty block.

    >>> _content_indent("|\\n    a\\n    b\\n", "a\\nb\\n")
    4
    >>> _content_indent("|2\\n    a\\n  b\\n", "  a\\nb\\n")  # the first line is indented more
    2
    """
    rest = value.lstrip("\n")
    kept = len(rest) - len(rest.lstrip(" "))
    for line in text.splitlines()[1:]:  # the first line holds the indicator
        if line.strip(" "):
            indent = len(line) - len(line.lstrip(" ")) - kept
            return indent if indent >= 0 and rest.startswith(line[indent:]) else None
    return None


def _next_event(parser: yaml.SafeLoader) -> yaml.Event:
    event: yaml.Event = parser.get_event()  # type: ignore[no-untyped-call]
    return event


def _short_tag(tag: str) -> str:
    """``tag:yaml.org,2002:int`` as the ``!!int`` a user would have written."""
    return "!!" + tag.removeprefix(_YAML_NS) if tag.startswith(_YAML_NS) else tag


def _describe_scalar(value: Scalar) -> str:
    if value is None:
        return "null"
    return f"{type(value).__name__} {value!r}"


def _kind(node: Node) -> str:
    return "a mapping" if isinstance(node, MapNode) else "a sequence"
