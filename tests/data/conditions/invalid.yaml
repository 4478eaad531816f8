# Invalid conditions: each `expr` must fail with `code` as its first diagnostic,
# located at character `at` (1-based) of the text. Compiled with the types of
# tests/test_conditions.py, params {radius, home_x, home_y} and variables
# {fsa_state, flag}. tests/data/conditions/expected.txt holds the formatted
# diagnostics with carets into this file.

# -- syntax -------------------------------------------------------------------
- expr: a < b < c
  code: cond-syntax
  at: 7
  note: comparisons do not chain
- expr: 1 < 2 == true
  code: cond-syntax
  at: 7
  note: a chain mixing == and <
- expr: count robot where distance < 1.0 == 0
  code: cond-syntax
  at: 34
  note: the where clause swallows '== 0'; the hint says to parenthesise
- expr: 1 +
  code: cond-syntax
  at: 4
  note: ends after an operator
- expr: (1 + 2
  code: cond-syntax
  at: 7
  note: unclosed parenthesis
- expr: any
  code: cond-syntax
  at: 4
  note: quantifier without a type
- expr: any 3
  code: cond-syntax
  at: 5
  note: quantifier over a number
- expr: any item where
  code: cond-syntax
  at: 15
  note: empty where clause
- expr: x = 1
  code: cond-syntax
  at: 3
  note: single = with a hint
- expr: me.x > 0 && true
  code: cond-syntax
  at: 10
  note: C-style and
- expr: me.x > 0 || true
  code: cond-syntax
  at: 10
  note: C-style or
- expr: '!true'
  code: cond-syntax
  at: 1
  note: C-style not
- expr: "'abc"
  code: cond-syntax
  at: 1
  note: unterminated string
- expr: 'me.behaviour == "a\q"'
  code: cond-syntax
  at: 19
  note: unknown escape
- expr: me
  code: cond-syntax
  at: 3
  note: me without a field
- expr: var
  code: cond-syntax
  at: 4
  note: var without a name
- expr: me.
  code: cond-syntax
  at: 4
  note: me. without a name
- expr: me.any
  code: cond-syntax
  at: 4
  note: a keyword is not a field name
- expr: x.y.z
  code: cond-syntax
  at: 2
  note: no attribute access on names
- expr: ().__class__
  code: cond-syntax
  at: 2
  note: empty parentheses (security)
- expr: me.id.__class__
  code: cond-syntax
  at: 6
  note: no attribute access on fields (security)
- expr: '[1, 2]'
  code: cond-syntax
  at: 1
  note: a list outside 'in'
- expr: me.behaviour in "help"
  code: cond-syntax
  at: 17
  note: in needs a list
- expr: me.behaviour in [me.id]
  code: cond-syntax
  at: 18
  note: lists hold literals only
- expr: me.behaviour in ["a", "b"
  code: cond-syntax
  at: 26
  note: unclosed list
- expr: me.x == not true
  code: cond-syntax
  at: 9
  note: not is not an operand
- expr: 3abc > 1
  code: cond-syntax
  at: 2
  note: a number running into a name
- expr: $ > 1
  code: cond-syntax
  at: 1
  note: $ without a name
- expr: 1 2
  code: cond-syntax
  at: 3
  note: two operands without an operator
- expr: ''
  code: cond-syntax
  at: 1
  note: empty
- expr: max(1,) > 0
  code: cond-syntax
  at: 7
  note: trailing comma
- expr: not
  code: cond-syntax
  at: 4
  note: not without an operand
- expr: me.x ^ 2 > 1
  code: cond-syntax
  at: 6
  note: no power operator
- expr: abs(1)(2) > 0
  code: cond-syntax
  at: 7
  note: calling a call
- expr: getattr(me, "x")
  code: cond-syntax
  at: 11
  note: me without a field, inside a call (security)
- expr: me.x > 0 where true
  code: cond-syntax
  at: 10
  note: where without a quantifier
- expr: 'lambda: 1'
  code: cond-syntax
  at: 7
  note: Python syntax (security)
# -- depth --------------------------------------------------------------------
- expr: ((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((1))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))
  code: cond-depth
  at: 65
  note: 70 nested parentheses
- expr: not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not not true
  code: cond-depth
  at: 257
  note: 70 nested nots
- expr: 1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1+1 > 0
  code: cond-depth
  at: 128
  note: a chain of 70 additions is 69 levels deep
# -- types --------------------------------------------------------------------
- expr: '"a" < 3'
  code: cond-type
  at: 5
  note: a string ordered with a number
- expr: not 3
  code: cond-type
  at: 5
  note: not of a number
- expr: me.x + "m" > 1
  code: cond-type
  at: 6
  note: adding a string
- expr: me.x
  code: cond-type
  at: 1
  note: a number where a bool is required
- expr: count item
  code: cond-type
  at: 1
  note: a count where a bool is required
- expr: any item where distance
  code: cond-type
  at: 16
  note: a where clause that is a number
- expr: me.id == 3
  code: cond-type
  at: 7
  note: an id compared with a number
- expr: me.x == none
  code: cond-type
  at: 6
  note: a number that is never none
- expr: none < 1
  code: cond-type
  at: 6
  note: ordering none
- expr: -"a" == 1
  code: cond-type
  at: 2
  note: negating a string
- expr: true + 1 > 0
  code: cond-type
  at: 6
  note: arithmetic on a bool
- expr: me.behaviour in [1, "x"]
  code: cond-type
  at: 18
  note: a list item of another kind
- expr: abs("x") > 0
  code: cond-type
  at: 5
  note: a string argument for a number
- expr: sqrt(none) > 0
  code: cond-type
  at: 6
  note: none as an argument
- expr: any item where me.x and distance < 1
  code: cond-type
  at: 16
  note: and with a number operand
- expr: any communication where answered == 1
  code: cond-type
  at: 34
  note: a bool attribute compared with a number
- expr: any home where spot < 1
  code: cond-type
  at: 21
  note: ordering a point
- expr: $radius == "far"
  code: cond-type
  at: 9
  note: a float parameter compared with a string
# -- unknown names ------------------------------------------------------------
- expr: any itme where distance < 0.3
  code: cond-unknown-type
  at: 5
  note: misspelt type, with a did-you-mean
- expr: any item where colour == "red"
  code: cond-unknown-attribute
  at: 16
  note: an attribute the type does not declare
- expr: me.__class__
  code: cond-unknown-attribute
  at: 4
  note: no dunder fields on me (security)
- expr: me.postion == me.x
  code: cond-unknown-attribute
  at: 4
  note: misspelt field of me
- expr: any item where any robot where outer.colour == 1
  code: cond-unknown-attribute
  at: 38
  note: unknown field of the outer object
- expr: any item where any robot where held_by == me.id
  code: cond-unknown-attribute
  at: 32
  note: an attribute of the outer object, with the outer. hint
- expr: distance < 0.3
  code: cond-unknown-name
  at: 1
  note: an object field outside where
- expr: True
  code: cond-unknown-name
  at: 1
  note: Python's True
- expr: outer.x > 0
  code: cond-unknown-name
  at: 1
  note: outer at the top
- expr: any item where outer.x > 0
  code: cond-unknown-name
  at: 16
  note: outer in a where that is not nested
- expr: radius > 1
  code: cond-unknown-name
  at: 1
  note: a parameter without $
- expr: __import__("os")
  code: cond-unknown-function
  at: 1
  note: Python builtins do not exist (security)
- expr: distance(1, 2, 3, 4) < 1
  code: cond-unknown-function
  at: 1
  note: the function is dist
- expr: $radus > 1
  code: cond-unknown-param
  at: 1
  note: misspelt parameter
- expr: var.fsa_stat == "searching"
  code: cond-unknown-variable
  at: 5
  note: misspelt variable
# -- arity --------------------------------------------------------------------
- expr: dist(1, 2) < 1
  code: cond-arity
  at: 1
  note: too few arguments
- expr: min(1) < 2
  code: cond-arity
  at: 1
  note: a variadic function needs at least two
- expr: abs(1, 2) > 0
  code: cond-arity
  at: 1
  note: too many arguments
# -- several problems at once ----------------------------------------------------
- expr: foo(1) > $nope and var.zz and any itme
  code: cond-unknown-function
  at: 1
  note: four problems, all reported
- expr: '"a" < 1 or not 2 or me.nope'
  code: cond-type
  at: 5
  note: three problems, all reported
# -- block scalars (line after the indicator, column from the indentation) --------
- expr: |
    any item where
      colour == "red"
  code: cond-unknown-attribute
  at: 18
  note: a literal block over two lines
- expr: >-
    me.x == none
  code: cond-type
  at: 6
  note: a folded block
# -- a protocol's message (msg.) ----------------------------------------------------
- expr: "msg.utilty > 0.5"
  code: cond-unknown-message-field
  at: 5
  note: a misspelt field of the received message
