"""The closed vocabularies of the rule language, each spelled here once.

Other modules import these instead of writing the words again, so that
mypy flags a misspelt ``"hlb"`` in a style table as surely as in the parser:

* :data:`FileKind` -- the ``kind:`` of a mapfocus file (``mapfocus validate``,
  ``mapfocus schema KIND``, the JSON Schemas);
* :data:`Layer` -- the three layers of behaviours (section 3.4 of the paper),
  which are also the sections of a behaviour file.

Vocabularies declared in data rather than here: object types
(``mapfocus/data/builtin_types.yaml``) and message kinds
(``rules/messages.yaml``) and protocols (``protocols:`` of behaviour files).

>>> FILE_KINDS, LAYERS
(('rules', 'behaviours', 'scenario'), ('llb', 'hlb', 'cb'))
"""

from __future__ import annotations

from typing import Final, Literal, TypeAlias, get_args

__all__ = ["FILE_KINDS", "LAYERS", "FileKind", "Layer"]

FileKind: TypeAlias = Literal["rules", "behaviours", "scenario"]
#: Every file kind, in the order commands list them.
FILE_KINDS: Final[tuple[FileKind, ...]] = get_args(FileKind)

Layer: TypeAlias = Literal["llb", "hlb", "cb"]
#: Low level (one action), high level (a tree), cooperative (roles).
LAYERS: Final[tuple[Layer, ...]] = get_args(Layer)
