"""Plugins: one registry shape, passed as one bundle, filled from entry points.

The fast tests pass a bundle (:class:`mapfocus.lang.plugins.Plugins`) from
Python, with the example plugin of ``docs/examples/plugin`` imported from
its folder, and fake the entry points; the slow one installs that example
for real into a temporary folder and runs the command on files that use it.
"""

from __future__ import annotations

import importlib
import os
import re
import shutil
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

import mapfocus.registry as registry_module
from mapfocus.diagnostics import Diagnostics, Mark
from mapfocus.errors import ConfigError, MapFocusError, RegistryError
from mapfocus.focus.metrics import DEFAULT_REGISTRY, MetricRegistry, Radius
from mapfocus.lang.conditions import compile_condition
from mapfocus.lang.conditions.functions import BUILTIN_FUNCTIONS, DEFAULT_FUNCTIONS
from mapfocus.lang.manifests import BUILTIN_ACTION_MANIFESTS, DEFAULT_ACTIONS, resolve
from mapfocus.lang.plugins import Plugins
from mapfocus.lang.rules import builtin_types, check_rules, load_rules, load_rules_text
from mapfocus.lang.scenario import load_scenario
from mapfocus.lang.validate import validate_paths
from mapfocus.model.objecttypes import AttributeSpec, ObjectType, TypeRegistry
from mapfocus.registry import ENTRY_POINT_GROUPS, Registry

ROOT = Path(__file__).resolve().parents[1]
PLUGIN = ROOT / "docs" / "examples" / "plugin"

BEHAVIOURS = """\
version: 1
kind: behaviours
llb:
  Retreat:
    action: {action}
    with: {{type: robot, distance: 1.5, speed: 0.4}}
  Stay:
    action: stop
hlb:
  KEEP-CLEAR:
    tree:
      selector:
        memory: false
        children:
          - sequence:
              memory: false
              children:
                - condition: "{condition}"
                - Retreat
          - Stay
"""
RULES = """\
version: 1
kind: rules
imports: [behaviours.yaml]
focus:
  metrics:
    robot: {radius: {distance: 4.0, dims: 2}}
selector:
  initial: clear
  states:
    clear:
      rules:
        - {run: KEEP-CLEAR}
      final: true
"""


def write_files(folder: Path, *, action: str = "back_off",
                condition: str = "any robot where between(distance, 0.0, 1.5)") -> Path:
    """A behaviour file using ``action`` and ``condition`` and a rule file importing it."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "behaviours.yaml").write_text(BEHAVIOURS.format(action=action,
                                                              condition=condition))
    (folder / "rules.yaml").write_text(RULES)
    return folder / "rules.yaml"


@pytest.fixture
def extras(monkeypatch: pytest.MonkeyPatch) -> Iterator[ModuleType]:
    """The example plugin's module, imported from its folder (not installed)."""
    monkeypatch.syspath_prepend(str(PLUGIN))
    yield importlib.import_module("sentry_extras")


@pytest.fixture
def bundle(extras: ModuleType) -> Plugins:
    """The built-ins plus the example plugin, registered by its own hooks."""
    plugins = Plugins.builtin()
    extras.register_actions(plugins.actions)
    extras.register_conditions(plugins.conditions)
    return plugins


# -- the registry shape ---------------------------------------------------------------------


def test_every_kind_is_a_registry_wired_to_its_entry_point_group() -> None:
    plugins = Plugins.builtin()
    kinds = {"actions": plugins.actions, "conditions": plugins.conditions,
             "metrics": plugins.metrics, "types": plugins.types}
    for kind, reg in kinds.items():
        assert isinstance(reg, Registry)
        assert reg.plugin_kind == kind and kind in ENTRY_POINT_GROUPS
        assert reg.names() == sorted(reg) and len(reg) == len(reg.names()) > 0
        first = reg.names()[0]
        assert first in reg and reg.get(first) is reg.find(first)
        with pytest.raises(RegistryError, match="did you mean"):
            reg.get(first + "x")
    assert plugins.types.names() == sorted(builtin_types().object_types)


@given(st.lists(st.text(alphabet="abc", min_size=1, max_size=3), max_size=12))
def test_a_registry_lists_each_name_once_sorted_and_refuses_it_twice(names: list[str]) -> None:
    reg: Registry[int] = Registry("number")
    for i, name in enumerate(names):
        if name in reg:
            with pytest.raises(RegistryError, match="already registered"):
                reg.add(name, i)
        else:
            reg.add(name, i)
    assert reg.names() == sorted(set(names)) == list(reg)
    assert {n: reg.get(n) for n in reg} == {n: names.index(n) for n in set(names)}
    copy = reg.copy()
    copy.add("zzzz", -1)
    assert "zzzz" not in reg


def test_every_builtin_manifest_names_a_class_that_declares_it() -> None:
    for manifest in BUILTIN_ACTION_MANIFESTS:
        cls = resolve(manifest)
        assert cls.primitive == manifest.name
        assert dict(cls.params) == dict(manifest.params)


def test_builtin_bundles_are_fresh_and_the_default_is_one() -> None:
    a, b = Plugins.builtin(), Plugins.builtin()
    a.actions.register(type("Beep", (), {"primitive": "beep"}))
    assert "beep" in a.actions and "beep" not in b.actions and "beep" not in DEFAULT_ACTIONS
    default = Plugins.default()
    assert default is Plugins.default()
    assert (default.actions, default.conditions, default.metrics) == (
        DEFAULT_ACTIONS, DEFAULT_FUNCTIONS, DEFAULT_REGISTRY)
    mine = MetricRegistry()
    assert default.replace(metrics=mine).metrics is mine  # an empty registry is kept
    assert default.replace(metrics=mine).actions is default.actions


# -- a bundle passed from Python ------------------------------------------------------------


def test_a_bundle_makes_a_plugin_action_and_function_usable(tmp_path: Path,
                                                             bundle: Plugins,
                                                             extras: ModuleType) -> None:
    from mapfocus.robot.team import Team
    from mapfocus.sim.kinematic import RobotSpec, ScriptedWorld

    path = write_files(tmp_path)
    rules = load_rules(path, plugins=bundle)
    world = ScriptedWorld(robots=[RobotSpec("r0", (4.0, 5.0)), RobotSpec("r1", (4.6, 5.0))],
                          seed=3)
    before = world.position("r0").x - world.position("r1").x
    team = Team.build(rules, world, seed=3, plugins=bundle)
    leaves = list(team.brains["r0"].tree.root.iterate())
    assert any(isinstance(leaf, extras.BackOff) for leaf in leaves)
    team.run(80)
    # Both backed off from each other until the condition `between(...)` went false.
    gap = abs(world.position("r0").x - world.position("r1").x)
    assert gap > abs(before) + 0.5

    # The default bundle knows neither: the same files are invalid without it.
    with pytest.raises(ConfigError) as caught:
        load_rules(path)
    assert {d.code for d in caught.value.diagnostics} >= {"unknown-primitive",
                                                          "cond-unknown-function"}
    with pytest.raises(MapFocusError, match="back_off"):
        Team.build(rules, ScriptedWorld(robots=[RobotSpec("r0", (1, 1))], seed=1), seed=1)


def test_compile_robot_builds_the_leaves_from_the_bundle(tmp_path: Path, bundle: Plugins,
                                                         extras: ModuleType) -> None:
    import numpy as np

    from mapfocus.model.focusedmap import FocusedMap
    from mapfocus.robot.actions import RobotContext
    from mapfocus.robot.compiler import compile_robot
    from mapfocus.sim.kinematic import RobotSpec, ScriptedWorld

    rules = load_rules(write_files(tmp_path), plugins=bundle)
    world = ScriptedWorld(robots=[RobotSpec("r0", (2.0, 2.0))], seed=1)
    ctx = RobotContext("r0", world.robot("r0"), FocusedMap(), np.random.default_rng(1))
    brain = compile_robot(rules, ctx, plugins=bundle)
    assert [type(n).__name__ for n in brain.tree.root.iterate()
            if isinstance(n, extras.BackOff)] == ["BackOff"]
    assert brain.step().key == "KEEP-CLEAR"


def test_the_bundle_types_are_merged_with_the_file_own() -> None:
    types = TypeRegistry()
    types.add_object_type(ObjectType("crate", {"kg": AttributeSpec("kg", "float")}, "point"))
    plugins = Plugins(types=types)
    rules = load_rules_text("version: 1\nkind: rules\ntypes:\n  crate:\n    attributes: "
                            "{fragile: bool}\n  beacon: {}\nconditions:\n  heavy: "
                            "\"any crate where kg > 5 and fragile\"\n", plugins=plugins)
    assert sorted(rules.types.object_types) == ["beacon", "crate"]  # no built-in types
    assert sorted(rules.types.get("crate").attributes) == ["fragile", "kg"]
    assert rules.types.get("crate").placement == "point"
    assert sorted(types.get("crate").attributes) == ["kg"]  # the bundle's is untouched


def test_only_the_builtin_functions_count_as_pure(monkeypatch: pytest.MonkeyPatch,
                                                  extras: ModuleType) -> None:
    # The compiler keeps the result of a condition that calls built-ins only; a
    # plugin's function may read a clock or a generator, even one loaded into
    # a default registry (DEFAULT_FUNCTIONS is made the same way as this one).
    fake_installed(monkeypatch, {"mapfocus.conditions": [("x", extras.register_conditions)]})
    functions = BUILTIN_FUNCTIONS.copy().defer_plugins()

    def compiled(text: str) -> Any:
        return compile_condition(text, origin=Mark("<test>"), types=builtin_types(),
                                 functions=functions, diagnostics=Diagnostics())

    assert compiled("max(1.0, 2.0) < 3.0").pure
    assert not compiled("between(1.0, 0.0, 2.0)").pure


def _warned_here(caught: pytest.WarningsRecorder, pattern: str) -> None:
    """One DeprecationWarning matching ``pattern``, pointing at this file (the caller)."""
    hits = [w for w in caught if re.match(pattern, str(w.message))]
    assert [(w.category, w.filename) for w in hits] == [(DeprecationWarning, __file__)], [
        str(w.message) for w in caught]


def test_the_old_single_registry_keywords_still_work_with_a_warning(
        tmp_path: Path, bundle: Plugins, extras: ModuleType) -> None:
    path = write_files(tmp_path, condition="any robot where distance < 1.5")
    bare = MetricRegistry()  # knows no 'radius': proves the keyword is used
    with pytest.warns(DeprecationWarning) as caught:
        rules = load_rules(path, actions=bundle.actions)
    _warned_here(caught, r"load_rules\(actions=\.\.\.\) is deprecated since 0\.2")
    with pytest.warns(DeprecationWarning) as caught:
        load_rules_text("version: 1\nkind: rules\n", registry=bare)
    _warned_here(caught, r"load_rules_text\(registry=")
    with pytest.warns(DeprecationWarning) as caught:
        sink = Diagnostics()
        check_rules(path, sink, registry=bare, actions=bundle.actions)
    _warned_here(caught, r"check_rules\(registry=")
    _warned_here(caught, r"check_rules\(actions=")
    assert {d.code for d in sink.items} == {"unknown-metric"}
    with pytest.warns(DeprecationWarning) as caught:
        report = validate_paths([tmp_path], registry=bare)
    _warned_here(caught, r"validate_paths\(registry=")
    assert {"unknown-metric", "unknown-primitive"} <= {d.code for d in report.diagnostics}
    with pytest.warns(DeprecationWarning) as caught:
        load_scenario(ROOT / "scenarios" / "foraging.yaml", registry=DEFAULT_REGISTRY)
    _warned_here(caught, r"load_scenario\(registry=")

    import numpy as np

    from mapfocus.model.focusedmap import FocusedMap
    from mapfocus.robot.actions import RobotContext
    from mapfocus.robot.compiler import compile_robot
    from mapfocus.sim.kinematic import RobotSpec, ScriptedWorld

    world = ScriptedWorld(robots=[RobotSpec("r0", (2.0, 2.0))], seed=1)
    ctx = RobotContext("r0", world.robot("r0"), FocusedMap(), np.random.default_rng(1))
    with pytest.warns(DeprecationWarning) as caught:
        brain = compile_robot(rules, ctx, actions=bundle.actions)
    _warned_here(caught, r"compile_robot\(actions=")
    assert any(isinstance(n, extras.BackOff) for n in brain.tree.root.iterate())


# -- entry points ---------------------------------------------------------------------------


class FakeEntryPoint:
    """What importlib.metadata gives for one declared entry point."""

    def __init__(self, name: str, hook: Callable[[Any], None], group: str) -> None:
        self.name, self.value, self.group, self._hook = name, f"fake:{name}", group, hook

    def load(self) -> Callable[[Any], None]:
        return self._hook


def fake_installed(monkeypatch: pytest.MonkeyPatch,
                   hooks: dict[str, list[tuple[str, Callable[[Any], None]]]]) -> list[str]:
    """Pretend that ``hooks`` (group -> [(entry-point name, hook)]) are installed,
    in the order given; returns the list of groups looked up."""
    looked: list[str] = []

    def entry_points(*, group: str) -> list[FakeEntryPoint]:
        looked.append(group)
        return [FakeEntryPoint(n, h, group) for n, h in hooks.get(group, [])]

    monkeypatch.setattr(registry_module, "entry_points", entry_points)
    return looked


def test_installed_plugins_load_once_lazily_in_sorted_order(
        monkeypatch: pytest.MonkeyPatch, extras: ModuleType) -> None:
    order: list[str] = []

    def second(reg: Any) -> None:
        order.append("b")
        reg.register("twice", params=("number",), returns="number")(lambda x: 2 * x)

    def first(reg: Any) -> None:
        order.append("a")
        extras.register_conditions(reg)

    looked = fake_installed(monkeypatch, {"mapfocus.conditions": [("b", second), ("a", first)]})
    functions = BUILTIN_FUNCTIONS.copy().defer_plugins()
    assert looked == [] and order == []  # nothing happens before the first read
    assert {"between", "twice"} <= set(functions.names())
    assert order == ["a", "b"]  # sorted by name, not in the order installed
    functions.names()
    "twice" in functions  # noqa: B015 - a read, which must not load again
    assert order == ["a", "b"] and looked == ["mapfocus.conditions"]


def test_a_broken_plugin_is_named_and_keeps_failing(monkeypatch: pytest.MonkeyPatch) -> None:
    def broken(reg: Any) -> None:
        raise ImportError("No module named 'numpyy'")

    fake_installed(monkeypatch, {"mapfocus.actions": [("bad-plugin", broken)]})
    actions = Plugins.builtin().actions.defer_plugins()
    for _ in range(2):  # not once and then silently without it
        with pytest.raises(RegistryError, match=r"plugin entry point 'bad-plugin' "
                           r"\(fake:bad-plugin\) in group 'mapfocus.actions' failed: "
                           r"ImportError: No module named 'numpyy'"):
            actions.names()


def test_a_plugin_that_registers_a_builtin_name_again_is_named(
        monkeypatch: pytest.MonkeyPatch) -> None:
    def clash(reg: MetricRegistry) -> None:
        reg.register(Radius)

    fake_installed(monkeypatch, {"mapfocus.metrics": [("clash", clash)]})
    with pytest.raises(RegistryError, match=r"'clash' .* metric 'radius' is already registered"):
        MetricRegistry.with_builtins().load_plugins()


def test_the_default_bundle_types_load_the_types_group(monkeypatch: pytest.MonkeyPatch) -> None:
    def crates(types: TypeRegistry) -> None:
        types.add_object_type(ObjectType("crate", {"kg": AttributeSpec("kg", "float")}))
        types.add_object_type(ObjectType("item", {"colour": AttributeSpec("colour", "str")}))

    fake_installed(monkeypatch, {"mapfocus.types": [("crates", crates)]})
    types = builtin_types().copy().defer_plugins()  # how Plugins.default() makes its own
    rules = load_rules_text("version: 1\nkind: rules\nconditions:\n  c: \"any crate where kg > "
                            "1\"\n  d: \"any item where colour == 'red'\"\n",
                            plugins=Plugins(types=types))
    assert {"crate", "item", "robot"} <= set(rules.types.object_types)
    assert "held_by" in rules.types.get("item").attributes  # built-in attributes kept


def test_primitives_lists_the_default_bundle(capsys: pytest.CaptureFixture[str]) -> None:
    import json

    from mapfocus.cli import main

    assert main(["primitives", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["name"] for r in rows if r["kind"] == "action"] == DEFAULT_ACTIONS.names()
    assert [r["name"] for r in rows if r["kind"] == "function"] == DEFAULT_FUNCTIONS.names()


# -- the example package, installed for real ------------------------------------------------


def _run(args: list[str], target: Path, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(target), env.get("PYTHONPATH")) if p)
    return subprocess.run([sys.executable, "-m", "mapfocus.cli", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300, check=False)


@pytest.mark.slow
def test_the_installed_example_plugin_is_listed_and_validated(tmp_path: Path) -> None:
    # Built from a copy: setuptools writes build/ and *.egg-info beside the sources.
    source = shutil.copytree(PLUGIN, tmp_path / "plugin",
                             ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
    target = tmp_path / "site"
    pip = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "--no-build-isolation",
         "--no-index", "--quiet", "--target", str(target), str(source)],
        capture_output=True, text=True, timeout=600, check=False)
    assert pip.returncode == 0, pip.stderr
    assert (target / "sentry_extras.py").is_file()

    listed = _run(["primitives"], target, tmp_path)
    assert listed.returncode == 0, listed.stderr
    assert "  back_off: Move straight away from the nearest focused object" in listed.stdout
    assert "  between: True when lo <= x <= hi" in listed.stdout

    good = write_files(tmp_path / "good")
    ok = _run(["validate", str(good.parent)], target, tmp_path)
    assert (ok.returncode, ok.stdout.strip().splitlines()[-1]) == (0, "2 files valid"), ok.stdout

    bad = write_files(tmp_path / "bad", action="back_of",
                      condition="any robot where betwen(distance, 0.0, 1.5)")
    failed = _run(["validate", str(bad.parent)], target, tmp_path)
    report = failed.stdout + failed.stderr
    assert failed.returncode == 1, report
    assert re.search(r"unknown action primitive 'back_of'.*did you mean 'back_off'\?", report)
    assert re.search(r"unknown function 'betwen'.*did you mean 'between'\?", report)

    # Without the plugin on the path, the good files are not valid: the plugin did it.
    alone = _run(["validate", str(good.parent)], tmp_path / "nothing", tmp_path)
    assert alone.returncode == 1
    assert "unknown action primitive 'back_off'" in alone.stdout + alone.stderr
