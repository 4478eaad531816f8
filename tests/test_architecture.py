"""The architecture, checked: layers, no import cycles, a light ``import mapfocus``,
the old import paths, and ``__all__`` everywhere.

The layer contracts themselves live in pyproject.toml (``[tool.importlinter]``)
and ``lint-imports`` runs in the README's test command; these tests show that
the contracts can fail, and check what import-linter cannot express.
"""

from __future__ import annotations

import importlib
import os
import pkgutil
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import grimp
import networkx as nx
import pytest

import mapfocus
from mapfocus._compat import MOVED_MODULES

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ("model", "focus", "runtime", "lang", "bt", "robot", "sim", "viz", "experiments",
          "bench")


def _graph() -> grimp.ImportGraph:
    return grimp.build_graph("mapfocus", exclude_type_checking_imports=True)


def test_the_package_has_no_import_cycle() -> None:
    graph = _graph()
    g = nx.DiGraph()
    for module in graph.modules:
        for imported in graph.find_modules_directly_imported_by(module):
            g.add_edge(module, imported)
    cycles = sorted(sorted(c) for c in nx.strongly_connected_components(g) if len(c) > 1)
    assert cycles == [], f"import cycles: {cycles}"


def _lint(tree: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    command = "from importlinter.cli import lint_imports_command; lint_imports_command()"
    return subprocess.run([sys.executable, "-c", command, "--config",
                           str(tree / "pyproject.toml"), "--no-cache"],
                          cwd=tree, env=env, capture_output=True, text=True, timeout=300)


@pytest.mark.slow
def test_lint_imports_catches_a_model_module_importing_the_simulator(tmp_path: Path) -> None:
    """The contracts are not vacuous: the tree as it is passes; one upward
    import in the model layer breaks the layers and the forbidden contracts."""
    tree = tmp_path / "tree"
    shutil.copytree(ROOT / "mapfocus", tree / "mapfocus",
                    ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", tree / "pyproject.toml")
    clean = _lint(tree)
    assert clean.returncode == 0, clean.stdout + clean.stderr
    space = tree / "mapfocus" / "model" / "space.py"
    space.write_text(space.read_text(encoding="utf-8") + "\nimport mapfocus.sim  # noqa\n",
                     encoding="utf-8")
    broken = _lint(tree)
    assert broken.returncode != 0
    assert "mapfocus.model is not allowed to import mapfocus.sim" in broken.stdout
    assert "mapfocus.model.space -> mapfocus.sim" in broken.stdout


@pytest.mark.slow
def test_import_mapfocus_loads_neither_py_trees_nor_the_behaviour_half() -> None:
    heavy = ("py_trees", "networkx", "pymunk", "matplotlib", "mapfocus.lang", "mapfocus.robot",
             "mapfocus.sim")
    code = (f"import sys, mapfocus; print(sorted(m for m in {heavy!r} if m in sys.modules));"
            " mapfocus.compile_robot; print('py_trees' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120).stdout.split("\n")
    assert out[0] == "[]"
    assert out[1] == "True"  # the behaviour half loads on first use


def test_the_lazy_names_are_the_real_objects() -> None:
    from mapfocus.lang.rules import load_rules
    from mapfocus.robot.team import Team

    assert mapfocus.Team is Team
    assert mapfocus.load_rules is load_rules
    assert set(mapfocus.__all__) <= set(dir(mapfocus))
    for name in mapfocus.__all__:
        assert getattr(mapfocus, name) is not None
    with pytest.raises(AttributeError, match="no attribute 'nothing_here'"):
        _ = mapfocus.nothing_here  # type: ignore[attr-defined]


@pytest.mark.parametrize("old", sorted(MOVED_MODULES))
def test_an_old_module_path_still_works_and_warns(old: str) -> None:
    new = importlib.import_module(MOVED_MODULES[old])
    parent = old.rpartition(".")[0]
    if parent in MOVED_MODULES:  # its own warning is the parent's test
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            importlib.import_module(parent)
    sys.modules.pop(old, None)
    expected = f"{old} is deprecated.*import {MOVED_MODULES[old]}"
    with pytest.warns(DeprecationWarning, match=expected):
        module = importlib.import_module(old)
    assert module is new
    sys.modules.pop(old, None)


def test_renamed_classes_keep_their_old_names_for_one_release() -> None:
    from mapfocus.focus import metrics
    from mapfocus.lang import selector

    with pytest.warns(DeprecationWarning, match="SelectorFSA"):
        assert selector.Selector is selector.SelectorFSA  # type: ignore[attr-defined]
    with pytest.warns(DeprecationWarning, match="EverywhereMetric"):
        assert metrics.Everywhere_ is metrics.EverywhereMetric  # type: ignore[attr-defined]
    with pytest.raises(AttributeError):
        _ = selector.NoSuchName  # type: ignore[attr-defined]


def _modules() -> list[str]:
    names = ["mapfocus"]
    for info in pkgutil.walk_packages(mapfocus.__path__, "mapfocus."):
        names.append(info.name)
    return sorted(names)


@pytest.mark.parametrize("name", _modules())
def test_every_module_declares_its_public_names(name: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        try:
            module = importlib.import_module(name)
        except ImportError as exc:  # an optional extra that is not installed
            pytest.skip(f"{name}: {exc}")
    exported = getattr(module, "__all__", None)
    assert isinstance(exported, list | tuple), f"{name} has no __all__"
    missing = [n for n in exported if not hasattr(module, n) and n not in getattr(
        module, "_LAZY", {})]
    assert missing == [], f"{name}.__all__ names what it does not define: {missing}"


@pytest.mark.parametrize("layer", LAYERS)
def test_each_layer_says_what_it_may_and_must_never_import(layer: str) -> None:
    doc = importlib.import_module(f"mapfocus.{layer}").__doc__ or ""
    assert "may import" in doc and "never import" in doc, f"mapfocus.{layer}'s docstring"
