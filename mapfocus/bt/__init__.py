"""The behaviour-tree layer: tree specs turned into genuine py_trees trees.

What is here
    * :mod:`mapfocus.bt.build` -- a tree spec (:mod:`mapfocus.lang.treespec`)
      built into py_trees, stock or lean.
    * :mod:`mapfocus.bt.lean` -- lean subclasses of py_trees' classes: the same
      semantics and status traces, with compiled ticks.
    * :mod:`mapfocus.bt.clock` -- the tree's clock; :mod:`mapfocus.bt.status`
      -- the status values as module constants, aliased in one place.

What it may import
    :mod:`mapfocus.errors`, :mod:`mapfocus.diagnostics`, ``model``, ``focus``,
    ``runtime`` and ``lang`` (for the tree specs); py_trees.

What it must never import
    ``robot``, ``sim`` or anything above them: the leaves are handed in by the
    robot layer, through the spec's leaf factory.
"""

__all__: list[str] = []
