"""Behaviour trees: the intermediate form of compiled behaviours and its
translation into genuine py_trees trees (see :mod:`mapfocus.lang.treespec`)."""
