"""The behaviour-tree layer: tree specs turned into genuine py_trees trees.

What is here
    * :mod:`mapfocus.bt.build` -- a tree spec (:mod:`mapfocus.lang.treespec`)
      built into py_trees, stock or lean.
    * :mod:`mapfocus.bt.lean` -- lean subclasses of py_trees' classes: the same
      semantics and status traces, with compiled ticks.
    * :mod:`mapfocus.bt.clock` -- the tree's clock; :mod:`mapfocus.bt.status`
      -- the status values as module constants, aliased in one place.
    * :mod:`mapfocus.bt.groot2` -- BT.CPP 4's Groot2 monitor protocol: a
      server per tree, a client; :mod:`mapfocus.bt.btlog` -- Groot2
      ``.btlog`` files, written and read; :mod:`mapfocus.bt.teamview` --
      the terminal team view of ``mapfocus monitor``.
    * :mod:`mapfocus.bt.btcpp` -- BehaviorTree.CPP format-4 XML of a tree
      spec (typed TreeNodesModel, Groot2 uids), its model check and the
      port-free copy BT.CPP ticks; :mod:`mapfocus.bt.btcpp_import` -- such
      XML imported as a behaviour file.

What it may import
    :mod:`mapfocus.errors`, :mod:`mapfocus.diagnostics`, ``model``, ``focus``,
    ``runtime`` and ``lang`` (for the tree specs); py_trees; ``zmq`` (the
    ``monitor`` extra) in :mod:`mapfocus.bt.groot2` only, after
    :func:`mapfocus.extras.require`.

What it must never import
    ``robot``, ``sim`` or anything above them: the leaves are handed in by the
    robot layer, through the spec's leaf factory.
"""

__all__: list[str] = []
