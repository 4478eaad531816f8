"""The condition language of the Selector and of behaviour trees (sections 3.3, 4.3).

The Selector "takes as input the focused map ... and sets a set of boolean
conditions which will trigger the appropriate behavior". Those conditions are
written in YAML as small expressions over the robot's focused map and its own
state, for example::

    any item where distance < 0.3
    me.holding != none and not any robot where dist(x, y, $home_x, $home_y) < 1.5
    any communication where kind == "help" and addressee == "*"

An expression is compiled once, when the rule file is checked, and evaluated
on every tick. Compiling runs a tokenizer, a Pratt parser with an explicit
depth limit, and a static checker, and reports every problem it finds as a
located :class:`~mapfocus.diagnostics.Diagnostic`; nothing is ever handed to
Python's ``eval``. A valid expression becomes a tree of Python closures that
never raises, whatever the data in the focused map::

    >>> from mapfocus.diagnostics import Diagnostics, Mark
    >>> from mapfocus.model.space import Point
    >>> from mapfocus.model.objecttypes import ObjectType, TypeRegistry
    >>> from mapfocus.model.robotstate import RobotState
    >>> from mapfocus.model.worldobject import WorldObject
    >>> types = TypeRegistry({"item": ObjectType("item"), "robot": ObjectType("robot")})
    >>> sink = Diagnostics()
    >>> near = compile_condition("any item where distance < 0.3", origin=Mark("b.yaml", 4, 12),
    ...                          types=types, diagnostics=sink)
    >>> view = MapView([WorldObject("i1", "item", Point(0.2, 0.1))], RobotState("r1"))
    >>> near.test(view), near.types_used
    (True, frozenset({'item'}))
    >>> compile_condition("any itme where distanse < 0.3", origin=Mark("b.yaml", 4, 12),
    ...                   types=types, diagnostics=sink) is None
    True
    >>> for d in sink.items:
    ...     print(d.format())
    b.yaml:4:16: error[cond-unknown-type]: unknown object type 'itme'; did you mean 'item'?

Grammar
    In EBNF, from the loosest binding to the tightest::

        condition   = expr ;
        expr        = disjunction ;
        disjunction = conjunction { "or" conjunction } ;
        conjunction = negation { "and" negation } ;
        negation    = "not" negation | comparison ;
        comparison  = sum [ compare_op sum | [ "not" ] "in" list ] ;   (* no chains *)
        compare_op  = "<" | "<=" | ">" | ">=" | "==" | "!=" ;
        sum         = product { ( "+" | "-" ) product } ;
        product     = unary { ( "*" | "/" ) unary } ;
        unary       = "-" unary | primary ;
        primary     = literal | "(" expr ")" | quantifier | call | reference ;
        quantifier  = qword NAME [ "where" expr ] | qword "(" NAME [ "where" expr ] ")"
                    | ( "argmin" | "argmax" ) "(" NAME [ "where" expr ] "," expr ")"
                    | selection "." NAME ;
        selection   = "nearest" "(" NAME [ "where" expr ] ")"
                    | ( "argmin" | "argmax" ) "(" NAME [ "where" expr ] "," expr ")" ;
        qword       = "any" | "all" | "count" | "min_distance" | "nearest" ;
        call        = NAME "(" [ expr { "," expr } ] ")" ;
        reference   = ( "me" | "var" | "outer" | "msg" ) "." NAME | "$" NAME | NAME ;
        list        = "[" [ item { "," item } ] "]" ;
        item        = literal | "-" NUMBER | "-" "inf" ;
        literal     = NUMBER | STRING | "true" | "false" | "none" | "inf" ;

    ``NUMBER`` is decimal (``3``, ``0.25``, ``.5``, ``1e-3``); ``STRING`` is
    ``"..."`` or ``'...'`` with the escapes ``\\\\ \\" \\' \\n \\t``; ``NAME`` is
    ``[A-Za-z_][A-Za-z0-9_]*``. The words ``and or not in any all count
    min_distance nearest argmin argmax where true false none inf me var
    outer msg`` are reserved.

    **Precedence of** ``where``: a ``where`` clause reaches as far right as it
    can -- to the end of the expression, a closing parenthesis or a comma --
    exactly like a Python ``lambda``. So
    ``any robot where id == me.partner and distance > 2.0`` tests both
    conditions on each robot, and ``count robot where distance < 1.0 == 0``
    is the chained comparison ``distance < 1.0 == 0`` inside the clause,
    which is an error; write ``(count robot where distance < 1.0) == 0``.
    ``not`` binds looser than comparisons (``not a == b`` is ``not (a == b)``)
    and cannot be an operand (``a == not b`` is a syntax error).

Names
    ``me.FIELD``
        The robot's own state: ``id`` (id), ``x``, ``y``, ``z``, ``heading``,
        ``time`` (numbers), ``holding``, ``partner`` (id or none) and
        ``behaviour`` (str or none).
    ``$name``
        A declared parameter of the parameterised behaviour (``params``).
    ``var.name``
        A declared variable of the robot (the ``variables:`` section of a rule
        or behaviour file; each robot has its own, set by the ``set`` action).
    bare ``NAME`` inside ``where``
        A field of the candidate object: ``id`` (id), ``type`` (str), ``x``,
        ``y``, ``z`` (numbers; none when located EVERYWHERE), ``distance``
        (2D distance to me; ``inf`` for EVERYWHERE), ``age`` (seconds since it
        was sensed or told: ``me.time - timestamp``), ``source`` (str),
        ``everywhere`` (bool) and ``at`` (its place, a point; none when
        located EVERYWHERE) -- or a declared attribute of the quantified
        type. A built-in field shadows an attribute of the same name. Outside
        ``where`` a bare name is an error.
    ``msg.NAME``
        In a protocol's transition (:mod:`mapfocus.lang.protocolspec`), a
        field of the message it received -- a declared field, or ``sender``,
        ``kind`` and ``to`` -- or, in a transition on an input given an
        offer, of that offer (with ``bid``). Anywhere else ``msg.`` is an
        error.
    ``outer.NAME``
        In a ``where`` nested in another ``where``, a field or attribute of
        the *enclosing* candidate, one level up:
        ``any item where any robot where dist(x, y, outer.x, outer.y) < 0.5``.
    ``SELECTION.NAME``
        A field or attribute of the object a selection written with
        parentheses chose: ``nearest(item where held_by == none).at`` (its
        place, a point), ``argmin(communication where kind == "claim",
        age).sender``; none when nothing matches.
    There is no other attribute access: ``x.y``, ``me.__class__`` and the
    like are errors.

Static types
    ``bool``, ``number``, ``str``, ``id`` (an object or robot id; compares with
    ``str`` and ``id``), ``point``, ``none`` and ``any`` (an attribute declared
    ``any``: accepted everywhere, checked when it runs). Attribute kinds map
    as ``str``/``type``/``message`` -> str, ``int``/``float``/``number`` ->
    number, ``bool``, ``id``, ``point``, ``any``; an unknown parameter kind is
    read as ``any``. Values read from outside -- attributes, parameters,
    variables, ``me.holding``, ``me.partner``, ``me.behaviour``, object
    coordinates -- may be none; only those may be compared with ``none``.

Semantics (evaluation never raises on a compiled condition)
    * ``any T`` over no object is false, ``all T`` true, ``count T`` is an int
      and ``min_distance T [where E]`` is the smallest ``distance`` of the
      matching objects, ``inf`` when there is none (a nan distance, from bad
      coordinates, is never the smallest).
    * Selections yield one object, as its ``id`` (static type ``id``, none
      when no object matches): ``nearest T [where E]`` the matching object
      with the smallest ``distance``; ``argmin(T [where E], KEY)`` and
      ``argmax(...)`` the one with the smallest or largest ``KEY``, a number
      read per candidate like a ``where`` clause (``argmin(robot where
      holding == none, distance)``). A none or nan key never wins; ties go to
      the smallest id. Store one in a variable (the ``set`` action) or aim an
      action at it (``move_to`` with ``target:``); read one of its fields
      with ``.NAME`` after the parenthesised form (``nearest(item).at``). Any
      quantifier may also be written with parentheses: ``count(item where
      distance < 1)``.
    * Numbers are floats (``count`` gives an int). ``x / 0`` is ``inf`` with
      the signs' product sign, ``0 / 0`` is ``nan``; overflow gives ``inf``.
    * none: arithmetic or a function call with a none argument gives none;
      ``<``, ``<=``, ``>``, ``>=`` with none are false; ``==`` is true only
      for none and none, ``!=`` is its negation. In a boolean position none
      counts as false (``not answered`` holds while ``answered`` is unset).
    * Data that does not match its declared kind reads as none (a number as
      nan where none is impossible, e.g. a bad timestamp); ``==`` between
      values of different kinds is false, never an error; ``true`` is not 1.
    * ``and``/``or`` short-circuit, ``any``/``all`` stop at the first
      deciding object.
    * A registered function is called only with arguments of its declared
      kinds; an ``ArithmeticError``, ``ValueError`` or ``TypeError`` it raises
      makes the call none, and so does a result not of its declared kind.

Work counting (:class:`WorkCounter`)
    Evaluating charges bounded on-board computation: ``conditions`` grows by
    one per :meth:`Condition.evaluate` or :meth:`Condition.test` call, and
    ``objects`` by one per candidate object a quantifier examines (evaluates
    its ``where`` clause for, or measures the distance of), including those
    of nested quantifiers, and only up to where ``any``/``all`` stop. ``any T``,
    ``all T`` and ``count T`` without ``where`` examine no candidate.

Locations
    ``origin`` is the mark of the YAML scalar's first character. For a plain
    or quoted scalar on one line (``style`` None, ``'`` or ``"``) a
    diagnostic at character ``i`` of the text is at ``origin.col + i``, plus
    1 for the opening quote. Given ``source``, the scalar's exact text in the
    file as the YAML loader keeps it
    (:class:`~mapfocus.lang.yamlsource.SourceSpan`), a quoted scalar is
    exact along its first source line: an escape (``\\"``, ``\\n``,
    ``\\x41``) or a doubled ``''`` there takes its true width. Otherwise a
    newline in the text (escaped ``\\n``) moves to the next line, counting
    from column 1. For block scalars (``|``, ``>``) the text starts on the
    line after the indicator, so the line is ``origin.line + 1 +`` the
    newlines before ``i`` and the column is ``block_indent + 1 +`` the
    column in that line (``block_indent``, the content's indentation,
    defaults to 2). YAML folds multi-line plain, quoted and ``>`` scalars
    into one line before we see them, so there the column counts along the
    folded text: exact on its first line only. Positions come from those
    arguments alone -- no file is ever read again -- so text from a string,
    a bundle or an editor buffer is placed exactly like text from a file.

Diagnostic codes
    ======================= =====================================================
    code                    meaning
    ======================= =====================================================
    cond-syntax             the text is not an expression of the grammar
    cond-depth              parentheses or operators nest deeper than the limit
    cond-too-long           the text is longer than ``ConditionLimits.max_length``
    cond-unknown-type       a quantifier names an object type never declared
    cond-unknown-attribute  ``me.``, ``outer.`` or a ``where`` names no such field
    cond-unknown-name       a bare name outside ``where``, or ``outer`` at the top
    cond-unknown-function   a call of a function the registry does not hold
    cond-unknown-param      ``$name`` is not a declared parameter
    cond-unknown-variable   ``var.name`` is not a declared variable
    cond-type               operands of the wrong type, or not the bool required
    cond-arity              a call with the wrong number of arguments
    ======================= =====================================================

Speed
    Closures are specialised when compiled (a comparison with a literal
    folds the literal in; static types decide where runtime guards are
    needed), so no node type is dispatched while evaluating.
    Measured with :mod:`timeit` on CPython 3.11 (a shared 2-core container),
    ``any item where distance < 0.3`` over 10 items, none within reach so
    all 10 are examined, takes 2.4-2.8 us per :meth:`Condition.test`, of
    which about 0.7 us is the fixed cost of one evaluation.

Modules
    One stage of compiling per module, each importing only those before it:
    :mod:`~mapfocus.lang.conditions.vocabulary` (reserved words, fields,
    static types, codes, limits), :mod:`~mapfocus.lang.conditions.functions`
    (the function registry and built-ins), :mod:`~mapfocus.lang.conditions.lexer`,
    :mod:`~mapfocus.lang.conditions.syntax` (the syntax tree),
    :mod:`~mapfocus.lang.conditions.parser`, :mod:`~mapfocus.lang.conditions.checker`
    (the typed tree), :mod:`~mapfocus.lang.conditions.values` (run-time
    values and operators), :mod:`~mapfocus.lang.conditions.evaluation`
    (views, work counter, evaluation context),
    :mod:`~mapfocus.lang.conditions.compiler` (closures),
    :mod:`~mapfocus.lang.conditions.locations` (file positions) and
    :mod:`~mapfocus.lang.conditions.condition` (:func:`compile_condition`).
    Import the public names from this package.
"""


from __future__ import annotations

from mapfocus.lang.conditions.checker import Ref, Typed
from mapfocus.lang.conditions.condition import Condition, compile_condition
from mapfocus.lang.conditions.evaluation import ConditionView, Fn, MapView, WorkCounter
from mapfocus.lang.conditions.functions import DEFAULT_FUNCTIONS, Function, FunctionRegistry
from mapfocus.lang.conditions.lexer import Token, TokenKind, tokenize
from mapfocus.lang.conditions.parser import ConditionSyntaxError, parse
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
    CODES,
    DEFAULT_LIMITS,
    FUNCTION_KINDS,
    KEYWORDS,
    KIND_TYPES,
    ME_FIELDS,
    OBJECT_FIELDS,
    QUANTIFIERS,
    ConditionLimits,
    DottedBase,
    Expect,
    FunctionKind,
    QuantifierKind,
    StaticType,
)

# Exactly the public names of the single module this package replaced.
__all__ = [
    "CODES",
    "DEFAULT_FUNCTIONS",
    "DEFAULT_LIMITS",
    "FUNCTION_KINDS",
    "KEYWORDS",
    "KIND_TYPES",
    "ME_FIELDS",
    "OBJECT_FIELDS",
    "QUANTIFIERS",
    "Binary",
    "BoolOp",
    "Call",
    "Condition",
    "ConditionLimits",
    "ConditionSyntaxError",
    "ConditionView",
    "Const",
    "Dotted",
    "DottedBase",
    "Expect",
    "Expr",
    "Fn",
    "Function",
    "FunctionKind",
    "FunctionRegistry",
    "InList",
    "MapView",
    "Name",
    "ParamRef",
    "Quantifier",
    "QuantifierKind",
    "Ref",
    "StaticType",
    "Token",
    "TokenKind",
    "Typed",
    "Unary",
    "WorkCounter",
    "compile_condition",
    "parse",
    "tokenize",
]
