"""The parser of the condition language: tokens to a syntax tree.

A Pratt parser (binding powers in ``_INFIX_BP``) over the tokens of
:func:`~mapfocus.lang.conditions.lexer.tokenize`, implementing the grammar
documented in :mod:`mapfocus.lang.conditions`. It recurses once per nesting
level and counts the levels, so that ``((((...))))`` ends in a ``cond-depth``
diagnostic rather than a :class:`RecursionError`; it stops at the first
syntax error, since after one the rest of the text cannot be read reliably::

    >>> parse("any item where distance < 0.3")
    ... # doctest: +NORMALIZE_WHITESPACE
    Quantifier(pos=4, start=0, kind='any', type_name='item',
               where=Binary(pos=24, start=15, op='<', left=Name(pos=15, start=15,
               name='distance'), right=Const(pos=26, start=26, value=0.3)), key=None,
               field=None, field_pos=-1)
    >>> parse_tree("a < b < c").message
    'comparisons do not chain'
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Literal

from mapfocus.errors import MapFocusError
from mapfocus.lang.conditions.lexer import Token, tokenize
from mapfocus.lang.conditions.syntax import (
    Binary,
    BoolOp,
    Call,
    Const,
    Dotted,
    Expr,
    InList,
    Name,
    ParamRef,
    Quantifier,
    Unary,
)
from mapfocus.lang.conditions.vocabulary import (
    COMPARE_OPS,
    DEFAULT_LIMITS,
    KEYED_SELECTIONS,
    LITERAL_WORDS,
    QUANTIFIERS,
    SELECTIONS,
    ConditionLimits,
    DottedBase,
    Problem,
    QuantifierKind,
)

__all__ = ["ConditionSyntaxError", "parse", "parse_tree"]

class ConditionSyntaxError(MapFocusError, ValueError):
    """:func:`parse` met text outside the grammar (compiling reports it instead)."""


class _ParseError(Exception):
    """Stops the parser at its (single) syntax error."""

    def __init__(self, problem: Problem) -> None:
        super().__init__(problem.message)
        self.problem = problem


_CMP_BP = 4
_INFIX_BP: Mapping[str, int] = {
    "or": 1, "and": 2, **dict.fromkeys(COMPARE_OPS, _CMP_BP), "in": _CMP_BP,
    "+": 5, "-": 5, "*": 6, "/": 6,
}
_NOT_BP = 2  # the operand of `not` stops at `and`/`or`
_NEG_BP = 6  # the operand of unary minus stops at `*`/`/`

# Keyword text -> its literal type, so the parser needs no casts.
_QUANTIFIER_KINDS: Mapping[str, QuantifierKind] = {
    "any": "any", "all": "all", "count": "count", "min_distance": "min_distance",
    "nearest": "nearest", "argmin": "argmin", "argmax": "argmax"}
_DOTTED_BASES: Mapping[str, DottedBase] = {"me": "me", "var": "var", "outer": "outer",
                                            "msg": "msg"}


def _describe(tok: Token) -> str:
    return "the end of the expression" if tok.kind == "end" else f"'{tok.text}'"


class _Parser:
    """A Pratt parser: one ``expr`` frame (plus one ``nud``) per nesting level."""

    def __init__(self, text: str, limits: ConditionLimits) -> None:
        self.toks = tokenize(text)
        self.i = 0
        self.depth = 0
        self.max_depth = limits.max_depth
        self.in_where = 0

    def parse(self) -> Expr:
        if self.peek().kind == "end":
            raise self.fail(self.peek(), "the condition is empty")
        node = self.expr(0)
        tok = self.peek()
        if tok.kind != "end":
            raise self.fail(tok, *self._leftover(tok))
        return node

    def _leftover(self, tok: Token) -> tuple[str, str | None]:
        if tok.text == ".":
            return ("'.' may only follow me, var or outer: there is no other attribute access",
                    None)
        if tok.text == "(":
            return ("only a function name can be called", None)
        return (f"unexpected {_describe(tok)} after a complete expression",
                "is an operator (and, or, ==, +, ...) missing?")

    # -- tokens --------------------------------------------------------------------------------
    def peek(self, k: int = 0) -> Token:
        return self.toks[min(self.i + k, len(self.toks) - 1)]

    def advance(self) -> Token:
        tok = self.peek()
        if tok.kind == "error":
            raise _ParseError(Problem(tok.pos, "cond-syntax", tok.text))
        self.i += 1
        return tok

    def expect(self, text: str, what: str) -> Token:
        tok = self.peek()
        if tok.text != text or tok.kind not in ("op", "kw"):
            raise self.fail(tok, f"expected {what}, got {_describe(tok)}")
        return self.advance()

    def fail(self, tok: Token, message: str, hint: str | None = None) -> _ParseError:
        if tok.kind == "error":  # a lexical error where the parser stopped wins
            return _ParseError(Problem(tok.pos, "cond-syntax", tok.text))
        return _ParseError(Problem(tok.pos, "cond-syntax", message, hint))

    def checked(self, node: Expr) -> Expr:
        if node.height > self.max_depth:
            raise _ParseError(Problem(node.pos, "cond-depth",
                                      f"the expression nests deeper than {self.max_depth} "
                                      "levels", "split it into simpler conditions"))
        return node

    # -- Pratt loop ------------------------------------------------------------------------------
    def expr(self, bp: int) -> Expr:
        self.depth += 1
        if self.depth > self.max_depth:
            raise _ParseError(Problem(self.peek().pos, "cond-depth",
                                      f"parentheses or operators nest deeper than "
                                      f"{self.max_depth} levels",
                                      "split it into simpler conditions"))
        left = self.nud(self.advance(), bp)
        compared = False
        while (lbp := self._infix_bp()) > bp:
            if lbp == _CMP_BP and compared:
                raise self.fail(self.peek(), "comparisons do not chain", self._chain_hint())
            left = self.checked(self.led(left, lbp))
            compared = lbp == _CMP_BP
        self.depth -= 1
        return left

    def _chain_hint(self) -> str:
        if self.in_where:
            return ("a 'where' clause reaches to the end of the expression: put the quantifier "
                    "in parentheses, e.g. '(count robot where distance < 1.0) == 0'")
        return "write 'a < b and b < c', or add parentheses"

    def _infix_bp(self) -> int:
        tok = self.peek()
        if tok.kind == "kw" and tok.text == "not" and self.peek(1).text == "in":
            return _CMP_BP
        if tok.kind not in ("op", "kw"):
            return 0
        return _INFIX_BP.get(tok.text, 0)

    # -- prefix positions ------------------------------------------------------------------------
    def nud(self, tok: Token, bp: int) -> Expr:
        if tok.kind == "num" or tok.kind == "str":
            return Const(tok.pos, tok.pos, tok.value)
        if tok.kind == "param":
            return ParamRef(tok.pos, tok.pos, str(tok.value))
        if tok.kind == "name":
            return self.call(tok) if self.peek().text == "(" else Name(tok.pos, tok.pos, tok.text)
        if tok.kind == "kw":
            return self.keyword(tok, bp)
        if tok.text == "(":
            inner = self.expr(0)
            self.expect(")", f"')' to close the '(' at character {tok.pos + 1}")
            return inner
        if tok.text == "-":
            return self.checked(Unary(tok.pos, tok.pos, "-", self.expr(_NEG_BP)))
        if tok.text == "[":
            raise self.fail(tok, "a list [...] may only follow 'in'")
        raise self.fail(tok, f"expected an expression, got {_describe(tok)}")

    def keyword(self, tok: Token, bp: int) -> Expr:
        word = tok.text
        if word in LITERAL_WORDS:
            return Const(tok.pos, tok.pos, LITERAL_WORDS[word])
        if word == "not":
            if bp > _NOT_BP:
                raise self.fail(tok, "'not' cannot be an operand here",
                                "put it in parentheses: 'a == (not b)'")
            return self.checked(Unary(tok.pos, tok.pos, "not", self.expr(_NOT_BP)))
        if word in QUANTIFIERS:
            return self.quantifier(tok)
        if word in _DOTTED_BASES:
            return self.dotted(tok)
        raise self.fail(tok, f"expected an expression, got {_describe(tok)}")

    def dotted(self, tok: Token) -> Expr:
        base = _DOTTED_BASES[tok.text]
        if self.peek().text != ".":
            what = {"me": "a field of mine", "var": "a variable name",
                    "outer": "a field of the enclosing object",
                    "msg": "a field of the received message"}[base]
            raise self.fail(self.peek(), f"'{base}' must be followed by '.' and {what}")
        self.advance()
        name = self.peek()
        if name.kind != "name":
            raise self.fail(name, f"expected a name after '{base}.', got {_describe(name)}")
        self.advance()
        return Dotted(name.pos, tok.pos, base, name.text)

    def quantifier(self, tok: Token) -> Expr:
        kind = _QUANTIFIER_KINDS[tok.text]
        keyed = kind in KEYED_SELECTIONS
        # Any quantifier may be written as a call, `nearest(item where ...)`; a
        # keyed selection must be, since its key follows a comma.
        paren = self.peek().text == "("
        if keyed and not paren:
            raise self.fail(self.peek(), f"'{kind}' is written {kind}(TYPE [where ...], KEY)",
                            f"e.g. '{kind}(robot where holding == none, distance)'")
        if paren:
            self.advance()
        tname = self.peek()
        if tname.kind != "name":
            raise self.fail(tname, f"expected an object type after '{kind}', got "
                                   f"{_describe(tname)}")
        self.advance()
        where = key = None
        if self.peek().kind == "kw" and self.peek().text == "where":
            self.advance()
            self.in_where += 1
            where = self.expr(0)
            self.in_where -= 1
        if keyed:
            if self.peek().text != ",":
                raise self.fail(self.peek(), f"expected ',' and the key that '{kind}' ranks "
                                f"by, got {_describe(self.peek())}",
                                f"e.g. '{kind}({tname.text}, distance)'")
            self.advance()
            self.in_where += 1  # the key is read per candidate, like a where clause
            key = self.expr(0)
            self.in_where -= 1
        field, field_pos = None, -1
        if paren:
            if self.peek().text != ")":
                raise self.fail(self.peek(), f"expected ')' to close '{kind}(', got "
                                f"{_describe(self.peek())}")
            self.advance()
            if kind in SELECTIONS and self.peek().text == ".":
                self.advance()  # a field of the selected object: nearest(item).at
                name = self.peek()
                if name.kind != "name":
                    raise self.fail(name, f"expected a field after '{kind}(...).', got "
                                          f"{_describe(name)}", "e.g. '.at', '.x' or '.sender'")
                self.advance()
                field, field_pos = name.text, name.pos
        return self.checked(Quantifier(tname.pos, tok.pos, kind, tname.text, where, key,
                                       field, field_pos))

    def call(self, name: Token) -> Expr:
        self.advance()  # "("
        args: list[Expr] = []
        if self.peek().text != ")":
            args.append(self.expr(0))
            while self.peek().text == ",":
                self.advance()
                args.append(self.expr(0))
        self.expect(")", f"',' or ')' in the call of '{name.text}'")
        return self.checked(Call(name.pos, name.pos, name.text, tuple(args)))

    # -- infix positions -------------------------------------------------------------------------
    def led(self, left: Expr, lbp: int) -> Expr:
        tok = self.advance()
        if tok.text in ("and", "or"):
            right = self.expr(lbp)
            op: Literal["and", "or"] = "and" if tok.text == "and" else "or"
            if isinstance(left, BoolOp) and left.op == op:  # flatten: same meaning, less depth
                return BoolOp(left.pos, left.start, op, (*left.operands, right))
            return BoolOp(tok.pos, left.start, op, (left, right))
        if tok.text in ("in", "not"):
            return self.in_list(left, tok)
        right = self.expr(lbp)
        return Binary(tok.pos, left.start, tok.text, left, right)

    def in_list(self, left: Expr, tok: Token) -> Expr:
        negated = tok.text == "not"
        if negated:
            self.advance()  # "in"
        self.expect("[", "'[' (a list of literals) after 'in'")
        items: list[Const] = []
        if self.peek().text != "]":
            items.append(self.list_item())
            while self.peek().text == ",":
                self.advance()
                items.append(self.list_item())
        self.expect("]", "',' or ']' in the list")
        return InList(tok.pos, left.start, negated, left, tuple(items))

    def list_item(self) -> Const:
        tok = self.advance()
        if tok.kind in ("num", "str") or (tok.kind == "kw" and tok.text in LITERAL_WORDS):
            value = tok.value if tok.kind != "kw" else LITERAL_WORDS[tok.text]
            return Const(tok.pos, tok.pos, value)
        nxt = self.peek()
        if tok.text == "-" and (nxt.kind == "num" or nxt.text == "inf"):
            self.advance()
            value = math.inf if nxt.text == "inf" else nxt.value
            assert isinstance(value, float)
            return Const(tok.pos, tok.pos, -value)
        raise self.fail(tok, "a list after 'in' holds literals only "
                             "(numbers, strings, true, false, none)")


def parse_tree(text: str, limits: ConditionLimits = DEFAULT_LIMITS) -> Expr | Problem:
    """The syntax tree of ``text``, or the :class:`~mapfocus.lang.conditions.vocabulary.Problem`
    at which the parser stopped (it stops at the first syntax error).

    >>> problem = parse_tree("me.x >")
    >>> problem.pos, problem.code, problem.message
    (6, 'cond-syntax', 'expected an expression, got the end of the expression')
    """
    try:
        return _Parser(text, limits).parse()
    except _ParseError as exc:
        return exc.problem


def parse(text: str, limits: ConditionLimits = DEFAULT_LIMITS) -> Expr:
    """The syntax tree of ``text``; raises :class:`ConditionSyntaxError` at the
    first syntax error.

    (:func:`~mapfocus.lang.conditions.compile_condition` is the checked entry
    point; this is for tools.)

    >>> parse("a + b * c")  # doctest: +NORMALIZE_WHITESPACE
    Binary(pos=2, start=0, op='+', left=Name(pos=0, start=0, name='a'),
           right=Binary(pos=6, start=4, op='*', left=Name(pos=4, start=4, name='b'),
                        right=Name(pos=8, start=8, name='c')))
    """
    tree = parse_tree(text, limits)
    if isinstance(tree, Problem):
        raise ConditionSyntaxError(f"{tree.code} at character {tree.pos}: {tree.message}")
    return tree
