"""The language layer: the YAML files users write, checked before anything is built.

What is here
    * :mod:`mapfocus.lang.yamlsource` -- the bounded YAML loader: nodes with
      their source positions; duplicate keys, YAML 1.1 booleans and oversized
      documents refused (the only module that imports yaml).
    * :mod:`mapfocus.lang.schema` and :mod:`mapfocus.lang.jsonschemas` --
      declarative schemas with located diagnostics, and their JSON Schemas.
    * :mod:`mapfocus.lang.rules` -- rule files (``kind: rules``): types,
      messages, the focus section (:mod:`mapfocus.lang.focusspec`), named
      conditions, behaviours and the Selector.
    * :mod:`mapfocus.lang.conditions` -- the condition language: its grammar,
      type checker and compiler.
    * :mod:`mapfocus.lang.behaviourfiles` -- LLB, HLB and CB files, expanded
      into tree specs (:mod:`mapfocus.lang.treespec`).
    * :mod:`mapfocus.lang.selector` -- the Selector section and its
      finite-state automaton; :mod:`mapfocus.lang.game` -- the ``choose:``
      game it plays.
    * :mod:`mapfocus.lang.manifests` -- the action primitives' manifests
      (name, typed parameters, documentation) that files are checked against.
    * :mod:`mapfocus.lang.scenario` -- scenario files; and
      :mod:`mapfocus.lang.validate` -- ``mapfocus validate``.
    * :mod:`mapfocus.lang.compute` -- the kinds of deliberation work and their
      costs (a scenario's ``compute:`` section).
    * :mod:`mapfocus.lang.reference` -- everything files may name, described
      whole: ``mapfocus primitives`` and ``docs/reference.md``.

What it may import
    :mod:`mapfocus.errors`, :mod:`mapfocus.diagnostics`,
    :mod:`mapfocus.registry`, :mod:`mapfocus.extras`, ``model``, ``focus``
    and ``runtime``; of third-party packages yaml (in the loader only) and
    networkx.

What it must never import
    ``bt``, ``robot``, ``sim`` or anything above them, and not py_trees: the
    language knows actions by their manifests, never by their classes, so
    ``mapfocus validate`` needs neither a robot nor a simulator.
"""

__all__: list[str] = []
