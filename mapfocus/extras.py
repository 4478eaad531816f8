"""Optional extras: which layer needs which third-party package, and what to say
when one is missing.

The core (model, focus, language, trees, ``mapfocus validate``, graphs as
data) installs with py-trees, numpy, pyyaml and networkx only. The rest is
in extras, named after the layer that needs them:

=============  =========================================  =================
extra          packages                                   needed by
=============  =========================================  =================
``sim``        pymunk, tqdm                               ``mapfocus run``
``viz``        matplotlib                                 pictures, figures
``experiments`` dask[distributed], pyarrow, scipy, tqdm   sweeps, reports
``monitor``    pyzmq                                      ``run --monitor``
``mcap``       mcap                                       ``run --mcap``
``dev``        all of them, and the test tools
=============  =========================================  =================

A layer calls :func:`require` before importing its packages, so a missing
one is a one-line :class:`MissingExtraError` naming the install command,
never a traceback:

>>> require("sim", "math")            # present: nothing happens
>>> try:
...     require("viz", "nopkg_xyz")
... except MissingExtraError as exc:
...     print(exc)
nopkg_xyz is not installed; it comes with the 'viz' extra: python3 -m pip install 'mapfocus[viz]'
"""

from __future__ import annotations

import importlib.util

from mapfocus.errors import MapFocusError

__all__ = ["EXTRA_OF", "MissingExtraError", "missing_extra", "require"]

EXTRA_OF = {
    "pymunk": "sim",
    "tqdm": "sim",
    "matplotlib": "viz",
    "PIL": "viz",
    "dask": "experiments",
    "distributed": "experiments",
    "pyarrow": "experiments",
    "scipy": "experiments",
    "zmq": "monitor",
    "mcap": "mcap",
}
"""The extra that brings each optional top-level package."""


class MissingExtraError(MapFocusError, ImportError):
    """An optional package is not installed; the message says which extra brings it."""

    def __init__(self, extra: str, missing: str) -> None:
        super().__init__(f"{missing} is not installed; it comes with the '{extra}' extra: "
                         f"python3 -m pip install 'mapfocus[{extra}]'")
        self.extra, self.missing = extra, missing


def require(extra: str, *modules: str) -> None:
    """Raise :class:`MissingExtraError` unless every one of ``modules`` can be imported."""
    for name in modules:
        if importlib.util.find_spec(name) is None:
            raise MissingExtraError(extra, name)


def missing_extra(exc: ModuleNotFoundError) -> MissingExtraError | None:
    """The :class:`MissingExtraError` that an import failure of an optional package
    means, or None when the missing module is not one of the extras'."""
    top = (exc.name or "").split(".")[0]
    extra = EXTRA_OF.get(top)
    return None if extra is None else MissingExtraError(extra, top)
