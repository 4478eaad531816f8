"""The lexer of the condition language: text to tokens.

:func:`tokenize` never raises: a character outside the language ends the
list with an ``error`` token that says what is wrong (and, for characters
borrowed from other languages, what to write instead), which the parser
reports at that position::

    >>> [(t.kind, t.text) for t in tokenize("$radius != 'a'")]
    [('param', '$radius'), ('op', '!='), ('str', "'a'"), ('end', '')]
    >>> tokenize("me.x = 1")[-1]
    Token(kind='error', text="unexpected character '='; use '==' to compare", pos=5, value=None)
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Literal, TypeAlias

from mapfocus.lang.conditions.vocabulary import KEYWORDS

__all__ = ["Token", "TokenKind", "tokenize"]

TokenKind: TypeAlias = Literal["num", "str", "name", "kw", "param", "op", "end", "error"]


@dataclass(frozen=True, slots=True)
class Token:
    """A lexeme at character ``pos``; ``text`` is the message for ``error``."""

    kind: TokenKind
    text: str
    pos: int
    value: float | str | None = None


_NUMBER_RE = re.compile(r"(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_IDENT_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_OPS2 = ("<=", ">=", "==", "!=")
_OPS1 = "<>+-*/()[],."
_SPACE = " \t\r\n"
_ESCAPES = {"\\": "\\", '"': '"', "'": "'", "n": "\n", "t": "\t"}
#: Characters people reach for from other languages, and what to write instead.
_MISTAKES = {"=": "use '==' to compare", "!": "use 'not'", "&": "use 'and'", "|": "use 'or'",
             "%": "there is no '%'; the operators are + - * /",
             "^": "there is no power operator; use sqrt, hypot or multiplication"}


def tokenize(text: str) -> list[Token]:
    """The tokens of ``text``, ending with an ``end`` or an ``error`` token.

    >>> [(t.kind, t.text) for t in tokenize("me.x >= 1.5e1")]
    [('kw', 'me'), ('op', '.'), ('name', 'x'), ('op', '>='), ('num', '1.5e1'), ('end', '')]
    """
    out: list[Token] = []
    i, n = 0, len(text)
    while i < n:
        ch = text[i]
        if ch in _SPACE:
            i += 1
            continue
        tok = _next_token(text, i)
        out.append(tok)
        if tok.kind == "error":
            return out
        i = tok.pos + len(tok.text)
    out.append(Token("end", "", n))
    return out


def _next_token(text: str, i: int) -> Token:
    ch = text[i]
    if ch.isascii() and (ch.isdigit() or (ch == "." and text[i + 1: i + 2].isdigit())):
        return _number(text, i)
    if ch.isascii() and (ch.isalpha() or ch == "_"):
        word = _IDENT_RE.match(text, i)
        assert word is not None  # guaranteed by the first character
        return Token("kw" if word.group() in KEYWORDS else "name", word.group(), i)
    if ch == "$":
        word = _IDENT_RE.match(text, i + 1)
        if word is None:
            return Token("error", "'$' must be followed by a parameter name", i)
        return Token("param", text[i: word.end()], i, word.group())
    if ch in "\"'":
        return _string(text, i)
    if text[i: i + 2] in _OPS2:
        return Token("op", text[i: i + 2], i)
    if ch in _OPS1:
        return Token("op", ch, i)
    hint = _MISTAKES.get(ch)
    return Token("error", f"unexpected character {ch!r}" + (f"; {hint}" if hint else ""), i)


def _number(text: str, i: int) -> Token:
    m = _NUMBER_RE.match(text, i)
    assert m is not None  # the caller saw a digit, or '.' and a digit
    after = text[m.end(): m.end() + 1]
    if after.isascii() and (after.isalnum() or after == "_"):
        return Token("error", f"a number cannot run into {after!r}", m.end())
    # float() of a string the regex proved decimal: a conversion, not code.
    return Token("num", m.group(), i, float(m.group()))


def _string(text: str, i: int) -> Token:
    quote, j, chars = text[i], i + 1, []
    while j < len(text) and text[j] != quote:
        ch = text[j]
        if ch == "\n":
            break
        if ch == "\\":
            esc = _ESCAPES.get(text[j + 1: j + 2])
            if esc is None:
                return Token("error", "unknown escape; use \\\\ \\\" \\' \\n or \\t", j)
            chars.append(esc)
            j += 2
            continue
        chars.append(ch)
        j += 1
    if j >= len(text) or text[j] != quote:
        return Token("error", f"unterminated string (no closing {quote!r})", i)
    return Token("str", text[i: j + 1], i, "".join(chars))

