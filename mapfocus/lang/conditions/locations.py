"""Where a problem in a condition stands in the YAML file that holds it.

The checker reports problems at character offsets of a condition's text;
the text is the *value* of a YAML scalar, which is not what the file holds:
quotes, escapes (``\\"``, ``\\x41``), doubled single quotes (``''``) and a
block scalar's indentation all stand between the two. :func:`mark_at` maps
an offset back to a line and column, following "Locations" in
:mod:`mapfocus.lang.conditions`. Everything it needs comes with the call --
the scalar's mark, style, block indentation and, from the YAML loader, its
exact source text (:class:`~mapfocus.lang.yamlsource.SourceSpan`) -- so a
condition read from a string, a bundle or an editor buffer is placed as
exactly as one read from a file, and a file is never opened again::

    >>> from mapfocus.diagnostics import Mark
    >>> text = 'kind == "a" and x'          # the value of: "kind == \\"a\\" and x"
    >>> source = '"kind == \\\\"a\\\\" and x"'  # the scalar as written, at column 7
    >>> mark_at(Mark("b.yaml", 3, 7), '"', text, text.index("x"), source=source)
    Mark(path='b.yaml', line=3, col=26)
    >>> mark_at(Mark("b.yaml", 3, 7), '"', text, text.index("x"))  # unknown source: 2 short
    Mark(path='b.yaml', line=3, col=24)
    >>> mark_at(Mark("b.yaml", 3, 7), "|", "a and\\n  b\\n", 8, block_indent=4)
    Mark(path='b.yaml', line=5, col=7)
"""

from __future__ import annotations

from mapfocus.diagnostics import Mark

__all__ = ["mark_at", "quoted_column"]

#: Source length of the escapes of a double-quoted scalar that are longer than
#: two characters (``\\xXX``, ``\\uXXXX``, ``\\UXXXXXXXX``); every other is two.
_ESCAPE_LEN = {"x": 4, "u": 6, "U": 10}


def mark_at(origin: Mark, style: str | None, text: str, offset: int,
            block_indent: int | None = None, source: str | None = None) -> Mark:
    """The file position of character ``offset`` of a scalar's ``text``.

    ``origin`` is the position of the scalar's first character (its opening
    quote, its block indicator), ``style`` its YAML style (None for plain),
    ``block_indent`` the indentation of a block scalar's content and
    ``source`` its exact source text; the last two may be unknown (None).
    """
    before = text[:offset]
    newlines = before.count("\n")
    col_in_line = offset - (before.rfind("\n") + 1)
    if style in ("|", ">"):
        indent = 2 if block_indent is None else block_indent
        return Mark(origin.path, origin.line + 1 + newlines, indent + 1 + col_in_line)
    if style in ("'", '"') and source is not None:
        col = quoted_column(source, style, offset)
        if col is not None:
            return Mark(origin.path, origin.line, origin.col + col)
    if newlines:
        return Mark(origin.path, origin.line + newlines, col_in_line + 1)
    quote = 1 if style in ("'", '"') else 0
    return Mark(origin.path, origin.line, origin.col + quote + offset)


def quoted_column(source: str, style: str, offset: int) -> int | None:
    """Where character ``offset`` of a quoted scalar's value stands in its
    ``source`` (0: the opening quote), when it stands on the first source line.

    Escapes and doubled single quotes take more than one source character
    for one character of the value. Past the first line YAML has folded the
    line break and the indentation around it, so there we do not know
    (None), and neither when ``source`` is not a scalar of this ``style``.

    >>> quoted_column("'it''s'", "'", 3), quoted_column('"\\\\x41b"', '"', 1)
    (5, 5)
    >>> quoted_column('"one\\n  two"', '"', 5) is None
    True
    """
    lines = source.splitlines()
    if not lines or not lines[0].startswith(style):
        return None
    line, folded = lines[0], len(lines) > 1
    i = 1
    for _ in range(offset):
        if i >= len(line) or _line_ends_at(line, i, style, folded):
            return None  # the characters up to `offset` reach past the first line
        if style == '"' and line[i] == "\\":
            i += _ESCAPE_LEN.get(line[i + 1: i + 2], 2)
        elif style == "'" and line.startswith("''", i):
            i += 2
        else:
            i += 1
    if i >= len(line) or (style == '"' and line[i:] == "\\"):
        return None
    return i


def _line_ends_at(line: str, i: int, style: str, folded: bool) -> bool:
    """Whether the value's characters on ``line`` end before ``line[i]``:
    at an escaped line break, or at the blanks YAML drops before a fold."""
    if style == '"' and line[i:] == "\\":
        return True
    return folded and not line[i:].strip(" \t")
