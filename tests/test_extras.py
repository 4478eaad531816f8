"""The core works without the extras, and a missing extra is one line naming its install.

The subprocesses here hide the optional packages (pymunk, matplotlib, dask,
scipy, pyarrow, tqdm, PIL) behind a meta-path finder that refuses them, as
an install without extras would: the same ModuleNotFoundError, raised by
the same import statements.
"""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from mapfocus.extras import EXTRA_OF, MissingExtraError, missing_extra, require

ROOT = Path(__file__).resolve().parents[1]

_HIDE = """
import sys, importlib.abc
HIDDEN = {hidden!r}
class Hide(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name.split('.')[0] in HIDDEN:
            raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)
        return None
sys.meta_path.insert(0, Hide())
from mapfocus.cli import main
sys.exit(main(sys.argv[1:]))
"""


def _core_only(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess[str]:
    code = _HIDE.format(hidden=sorted(EXTRA_OF))
    return subprocess.run([sys.executable, "-c", code, *args], cwd=cwd, capture_output=True,
                          text=True, timeout=300)


@pytest.mark.slow
def test_validate_and_graphs_as_data_need_no_extra(tmp_path: Path) -> None:
    done = _core_only("validate", "rules/", "behaviours/", "scenarios/")
    assert done.returncode == 0, done.stdout + done.stderr
    out = tmp_path / "g.json"
    done = _core_only("graph", "behaviours/foraging.yaml", "-o", str(out))
    assert done.returncode == 0, done.stderr
    assert '"nodes"' in out.read_text(encoding="utf-8")


@pytest.mark.slow
@pytest.mark.parametrize(("args", "extra", "package"), [
    (("run", "scenarios/foraging.yaml"), "sim", "pymunk"),
    (("graph", "behaviours/foraging.yaml", "-o", "{tmp}/g.svg"), "viz", "matplotlib"),
    (("monitor", "--once"), "monitor", "zmq"),
])
def test_a_command_without_its_extra_says_so_in_one_line(
        tmp_path: Path, args: tuple[str, ...], extra: str, package: str) -> None:
    done = _core_only(*(a.format(tmp=tmp_path) for a in args))
    assert done.returncode == 1
    lines = done.stderr.strip().splitlines()
    assert lines == [f"mapfocus: error: {package} is not installed; it comes with the "
                     f"'{extra}' extra: python3 -m pip install 'mapfocus[{extra}]'"]


def test_the_core_dependencies_are_the_four_and_each_extra_brings_its_packages() -> None:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    names = sorted(d.split(">")[0].split("[")[0].split("<")[0] for d in project["dependencies"])
    assert names == ["networkx", "numpy", "py-trees", "pyyaml"]
    extras = project["optional-dependencies"]
    for package, extra in EXTRA_OF.items():
        wanted = {"PIL": "matplotlib", "distributed": "dask",
                  "zmq": "pyzmq"}.get(package, package)
        assert any(d.startswith(wanted) for d in extras[extra]), (package, extra)
    # dev brings every extra: a list of what the tests import
    assert f"mapfocus[{','.join(sorted(set(EXTRA_OF.values()), key=list(extras).index))}]" \
        in extras["dev"]


def test_require_and_missing_extra() -> None:
    require("sim", "math")
    with pytest.raises(MissingExtraError, match=r"pip install 'mapfocus\[viz\]'"):
        require("viz", "no_such_module_for_mapfocus")
    found = missing_extra(ModuleNotFoundError("No module named 'scipy.stats'", name="scipy.stats"))
    assert found is not None and found.extra == "experiments" and found.missing == "scipy"
    assert missing_extra(ModuleNotFoundError("nope", name="not_an_extra")) is None
