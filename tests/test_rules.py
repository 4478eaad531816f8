"""Rule files at the library level: load_rules / load_rules_text / check_rules.

What users rely on: a valid file builds exactly the metrics it says (with
defaults filled and shorthands expanded), an invalid one raises
:class:`ConfigError` listing every problem with its position, imports merge,
and metrics registered in Python are usable by name.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

import mapfocus.focus.metrics
from mapfocus.diagnostics import Diagnostic, Diagnostics
from mapfocus.errors import ConfigError
from mapfocus.focus.config import FocusConfig
from mapfocus.focus.metrics import (
    NO_CONTEXT,
    BehaviourIn,
    ConcernsWithin,
    FieldOfView,
    FunctionMetric,
    MetricRegistry,
    Param,
    register_metric,
)
from mapfocus.lang.plugins import Plugins
from mapfocus.lang.rules import RuleSet, builtin_types, check_rules, load_rules, load_rules_text
from mapfocus.lang.validate import validate_paths
from mapfocus.model.objecttypes import AttributeSpec
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import Point
from mapfocus.model.worldobject import WorldObject

REPO = Path(__file__).resolve().parent.parent
CORPUS = Path(__file__).parent / "data" / "rules"
HEADER = "version: 1\nkind: rules\n"
BUILTIN = ["communication", "home", "intention", "item", "obstacle", "robot"]


def rules(body: str, name: str = "<rules>") -> RuleSet:
    return load_rules_text(HEADER + body, name)


def focus_of(metrics: str, settings: str = "") -> FocusConfig:
    """A FocusConfig from the lines under ``focus.metrics`` (indented 4)."""
    return rules("focus:\n" + settings + "  metrics:\n" + metrics).focus


def errors(text: str, name: str = "t.yaml") -> list[tuple[str, int, int]]:
    with pytest.raises(ConfigError) as caught:
        load_rules_text(text, name)
    return [(d.code, d.mark.line, d.mark.col) for d in caught.value.diagnostics]


def where(items: list[Diagnostic]) -> list[tuple[str, str, int, int]]:
    return [(d.mark.path, d.code, d.mark.line, d.mark.col) for d in items]


# -- invalid files: ConfigError lists every problem -------------------------------


def test_load_rules_raises_config_error_listing_every_problem(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.chdir(CORPUS)
    with pytest.raises(ConfigError) as caught:
        load_rules("several-errors.yaml")
    diags = caught.value.diagnostics
    assert [(d.code, d.mark.line) for d in diags] == [
        ("type", 4), ("enum", 7), ("enum", 9), ("enum", 12), ("range", 15),
        ("unknown-metric", 17), ("unknown-type", 18), ("param-range", 19), ("param-range", 19),
        ("unknown-attribute", 22), ("missing-param", 23), ("unknown-key", 24),
        ("unknown-key", 25),
    ]
    assert all(d.mark.path == "several-errors.yaml" for d in diags)
    # The exception's text is the formatted list, one line per problem.
    assert str(caught.value).splitlines() == [d.format() for d in diags]


INVALID_CASES = sorted(
    p.name for p in CORPUS.glob("*.yaml") if not p.name.startswith("valid-")
)


@pytest.mark.parametrize("name", INVALID_CASES)
def test_load_rules_agrees_with_validate_on_corpus(
    name: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(CORPUS)
    with pytest.raises(ConfigError) as caught:
        load_rules(name)
    assert caught.value.diagnostics
    assert caught.value.diagnostics == validate_paths([name]).diagnostics


def test_check_rules_collects_into_the_sink_and_returns_none() -> None:
    sink = Diagnostics()
    text = HEADER + "focus:\n  metrics:\n    item: {radus: 1}\n    itme: everywhere\n"
    assert check_rules("mine.yaml", sink, text=text) is None
    assert where(sink.sorted()) == [
        ("mine.yaml", "unknown-metric", 5, 12),
        ("mine.yaml", "unknown-type", 6, 5),
    ]


def test_load_rules_text_names_the_source_in_marks() -> None:
    with pytest.raises(ConfigError) as caught:
        load_rules_text(HEADER + "focus:\n  metrics:\n    item: radus\n")
    (d,) = caught.value.diagnostics
    assert d.format() == (
        "<rules>:5:11: error[unknown-metric]: unknown metric 'radus' (at focus.metrics.item); "
        "did you mean 'radius'?"
    )


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError) as caught:
        load_rules(tmp_path / "nope.yaml")
    assert where(caught.value.diagnostics) == [
        (str(tmp_path / "nope.yaml"), "file-unreadable", 1, 1)
    ]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("- version: 1\n", [("type", 1, 1)]),
        ("rules\n", [("type", 1, 1)]),
        ("", [("yaml-empty", 1, 1)]),
        (HEADER + "focus: []\n", [("type", 3, 8)]),
        (HEADER + "focus:\n", [("type", 3, 7)]),
        (HEADER + "focus:\n  metrics: [item]\n", [("type", 4, 12)]),
        (HEADER + "imports: common.yaml\n", [("type", 3, 10)]),
        (HEADER + "types: {puck: 3}\n", [("type", 3, 15)]),
        (HEADER + "focus:\n  default: {radus: 1}\n", [("unknown-metric", 4, 13)]),
        (HEADER + "focus:\n  enabled: 'false'\n", [("type", 4, 12)]),
        (HEADER + "focus:\n  strength: .nan\n", [("range", 4, 13)]),
        (HEADER + "focus:\n  metrics:\n    item: 3\n", [("metric-form", 5, 11)]),
        (HEADER + "focus:\n  metrics:\n    item: {everywhere: 3}\n", [("unknown-param", 5, 24)]),
        (HEADER + "focus:\n  metrics:\n    item: {radius: true}\n", [("param-type", 5, 20)]),
        (HEADER + "focus:\n  metrics:\n    item: {radius: }\n", [("missing-param", 5, 12)]),
        (HEADER + "focus:\n  metrics:\n    item: {all: {radius: 1}}\n", [("param-type", 5, 17)]),
        (HEADER + "focus:\n  metrics:\n    item: {behaviour_in: [a, 1]}\n",
         [("param-type", 5, 30)]),
        (HEADER + "focus:\n  metrics:\n    intention: {concerns_partner: [sender, to]}\n",
         [("unknown-attribute", 5, 44)]),
        ("version: 0\nkind: rules\n", [("unknown-version", 1, 10)]),
        ("version: true\nkind: rules\n", [("type", 1, 10)]),
        ("kind: rules\n", [("missing-key", 1, 1)]),
        ("{}\n", [("missing-key", 1, 1), ("missing-key", 1, 1)]),
        (HEADER + "imports: [self.yaml]\n", [("import-missing", 3, 11)]),
    ],
)
def test_more_mistakes(text: str, expected: list[tuple[str, int, int]]) -> None:
    assert errors(text) == expected


def test_metric_cannot_be_defined_twice_for_one_type() -> None:
    assert errors(HEADER + "focus:\n  metrics:\n    item: held_item\n    item: everywhere\n") == [
        ("yaml-duplicate-key", 6, 5)
    ]


# -- valid files: the right metrics -----------------------------------------------


@pytest.mark.parametrize(
    ("spec", "expected_repr", "bound"),
    [
        ("{radius: 1.5}", "radius(distance=1.5, dims=3)", 1.5),
        ("{radius: 2}", "radius(distance=2.0, dims=3)", 2.0),
        ("{radius: {distance: 2.0}}", "radius(distance=2.0, dims=3)", 2.0),
        ("{radius: {distance: 2.0, dims: 2}}", "radius(distance=2.0, dims=2)", 2.0),
        ("{ttl: 30}", "ttl(seconds=30.0)", None),
        ("everywhere", "everywhere()", None),
        ("{everywhere: }", "everywhere()", None),
        ("held_item", "held_item()", None),
        ("always", "always()", None),
        ("{fov: {angle: 90, range: 3}}",
         f"fov(angle=90.0, range=3.0, half_angle={math.pi / 4!r})", 3.0),
        ("{all: [{radius: 2}, {ttl: 5}]}",
         "all(metrics=(radius(distance=2.0, dims=3), ttl(seconds=5.0)))", 2.0),
        ("{any: [{radius: 2}, {radius: 4}]}",
         "any(metrics=(radius(distance=2.0, dims=3), radius(distance=4.0, dims=3)))", 4.0),
        ("{any: [held_item, {radius: 4}]}",
         "any(metrics=(held_item(), radius(distance=4.0, dims=3)))", None),
        ("{not: {radius: 1}}", "not(metric=radius(distance=1.0, dims=3))", None),
        ("{not: held_item}", "not(metric=held_item())", None),
        ("{addressed_to_me: {broadcast: false}}",
         "addressed_to_me(attribute='addressee', broadcast=False)", None),
        ("addressed_to_me", "addressed_to_me(attribute='addressee', broadcast=True)", None),
        ("{concerns_within: 2}", "concerns_within(radius=2.0, attribute='concerns', dims=2)",
         None),
        ("{concerns_within: {radius: 2, attribute: sender, dims: 3}}",
         "concerns_within(radius=2.0, attribute='sender', dims=3)", None),
        ("{concerns_partner: [addressee]}", "concerns_partner(attributes=('addressee',))", None),
        ("concerns_partner", "concerns_partner(attributes=('sender', 'concerns'))", None),
    ],
)
def test_metric_specs_build_the_right_metric(
    spec: str, expected_repr: str, bound: float | None
) -> None:
    metric = focus_of(f"    intention: {spec}\n").metric_for("intention")
    assert repr(metric) == expected_repr
    assert metric.bound() == bound


def test_behaviour_in_takes_a_list_of_names() -> None:
    metric = focus_of("    item: {behaviour_in: [search, go_home]}\n").metric_for("item")
    assert isinstance(metric, BehaviourIn)
    assert metric.behaviours == frozenset({"search", "go_home"})


def test_block_and_flow_styles_are_the_same() -> None:
    flow = focus_of("    item: {any: [held_item, {all: [{radius: 2.5}, {ttl: 30}]}]}\n")
    block = focus_of(
        "    item:\n"
        "      any:\n"
        "        - held_item\n"
        "        - all:\n"
        "            - radius: 2.5\n"
        "            - ttl: 30\n"
    )
    assert repr(flow.metric_for("item")) == repr(block.metric_for("item"))


def test_types_without_metric_use_the_default() -> None:
    plain = focus_of("    item: {radius: 1}\n")
    assert repr(plain.metric_for("robot")) == "everywhere()"
    with_default = focus_of("    item: {radius: 1}\n", "  default: {ttl: 5}\n")
    assert repr(with_default.metric_for("robot")) == "ttl(seconds=5.0)"
    assert repr(with_default.metric_for("item")) == "radius(distance=1.0, dims=3)"
    assert repr(with_default.metric_for("not-even-declared")) == "ttl(seconds=5.0)"


def test_focus_section_without_metrics() -> None:
    cfg = rules("focus:\n  default: held_item\n").focus
    assert cfg.metrics == {}
    assert repr(cfg.metric_for("item")) == "held_item()"


def test_no_focus_section_means_default_config() -> None:
    cfg = rules("types: {}\n").focus
    assert (dict(cfg.metrics), repr(cfg.default), cfg.enabled, cfg.strength) == (
        {}, "everywhere()", True, 1.0)
    assert not cfg.off


@pytest.mark.parametrize("settings", ["  enabled: false\n", "  strength: 0\n"])
def test_focus_off(settings: str) -> None:
    cfg = focus_of("    item: {radius: 1.0}\n", settings)
    assert cfg.off
    assert repr(cfg.metric_for("item")) == "always()"
    # The declared metrics are kept, for switching focus back on.
    assert repr(cfg.metrics["item"]) == "radius(distance=1.0, dims=3)"
    assert repr(cfg.switched_on().with_strength(1.0).metric_for("item")) == (
        "radius(distance=1.0, dims=3)"
    )


def test_strength_half_relaxes_every_bound() -> None:
    cfg = focus_of(
        "    item: {radius: 1.5}\n"
        "    robot: {radius: {distance: 2.0, dims: 2}}\n"
        "    obstacle: {fov: {angle: 90, range: 3}}\n"
        "    communication: {all: [everywhere, {ttl: 10}]}\n"
        "    home: everywhere\n",
        "  enabled: true\n  strength: 0.5\n",
    )
    assert (cfg.enabled, cfg.strength, cfg.off) == (True, 0.5, False)
    assert repr(cfg.metric_for("item")) == "radius(distance=3.0, dims=3)"
    assert repr(cfg.metric_for("robot")) == "radius(distance=4.0, dims=2)"
    fov = cfg.metric_for("obstacle")
    assert fov.bound() == 6.0
    assert isinstance(fov, FieldOfView)
    assert fov.half_angle == pytest.approx(math.pi - 0.5 * (math.pi - math.pi / 4))
    assert repr(cfg.metric_for("communication")) == (
        "all(metrics=(everywhere(), ttl(seconds=20.0)))"
    )
    assert repr(cfg.metric_for("home")) == "everywhere()"
    # Declared metrics are unchanged; only the effective ones are relaxed.
    assert repr(cfg.metrics["item"]) == "radius(distance=1.5, dims=3)"


def test_strength_changes_what_is_local() -> None:
    cfg = focus_of("    item: {radius: 1.5}\n", "  strength: 0.5\n")
    far = WorldObject("i9", "item", Point(2.5, 0))
    assert cfg.is_local(far, RobotState("r1", Point(0, 0)))
    assert not cfg.with_strength(1.0).is_local(far, RobotState("r1", Point(0, 0)))


# -- types and messages -------------------------------------------------------------


def test_builtin_types_are_always_known() -> None:
    ruleset = rules("focus:\n  metrics:\n    home: everywhere\n")
    assert sorted(ruleset.types.object_types) == BUILTIN
    assert ruleset.types.message_types == {}
    assert sorted(builtin_types().object_types) == BUILTIN
    assert builtin_types().object_types["communication"].placement == "everywhere"


def test_user_types_and_messages_end_up_in_the_ruleset(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(CORPUS)
    ruleset = load_rules("valid-user-type.yaml")
    assert ruleset.path == "valid-user-type.yaml"
    assert ruleset.files == ["valid-user-type.yaml"]
    assert sorted(ruleset.types.object_types) == sorted([*BUILTIN, "charger"])
    charger = ruleset.types.object_types["charger"]
    assert (charger.placement, charger.doc) == ("point", "a charging station")
    assert dict(charger.attributes) == {
        "owner": AttributeSpec("owner", "id"),
        "free": AttributeSpec("free", "bool", "nobody is charging"),
    }
    request = ruleset.types.message_types["charge_request"]
    assert dict(request.fields) == {
        "charger": AttributeSpec("charger", "id"),
        "level": AttributeSpec("level", "float"),
    }
    assert repr(ruleset.focus.metric_for("charger")) == (
        "any(metrics=(radius(distance=5.0, dims=2), "
        "concerns_within(radius=1.0, attribute='owner', dims=2)))"
    )


def test_attributes_added_to_a_builtin_type_are_merged(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(CORPUS)
    ruleset = load_rules("valid-messages.yaml")
    item = ruleset.types.object_types["item"]
    assert sorted(item.attributes) == ["colour", "held_by"]
    assert item.attributes["colour"] == AttributeSpec("colour", "str", "paint colour")
    assert item.placement == "point"  # kept from the built-in declaration
    assert sorted(ruleset.types.message_types) == ["help_answer", "help_call"]
    assert ruleset.types.message_types["help_call"].doc == "a robot asks for help with an item"
    assert ruleset.types.message_types["help_call"].fields["where"].kind == "point"
    # ... and the new attribute is usable by metrics of that type.
    extended = rules("types: {item: {attributes: {colour: str}}}\n"
                     "focus:\n  metrics:\n    item: {concerns_within: {radius: 1, "
                     "attribute: colour}}\n")
    metric = extended.focus.metric_for("item")
    assert isinstance(metric, ConcernsWithin)
    assert metric.attribute == "colour"


def test_declarations_do_not_leak_between_loads() -> None:
    rules("types: {item: {attributes: {colour: str}}, puck: {}}\n")
    later = rules("focus:\n  metrics:\n    item: everywhere\n")
    assert sorted(later.types.object_types["item"].attributes) == ["held_by"]
    assert "puck" not in later.types.object_types
    assert sorted(builtin_types().copy().object_types) == BUILTIN
    assert errors(HEADER + "focus:\n  metrics:\n    puck: everywhere\n") == [
        ("unknown-type", 5, 5)
    ]


def test_a_declared_type_is_usable_in_the_same_file() -> None:
    ruleset = rules("types:\n  beacon:\n    placement: everywhere\n    attributes: {channel: int}\n"
                    "focus:\n  metrics:\n    beacon: {addressed_to_me: {attribute: channel}}\n")
    assert ruleset.types.object_types["beacon"].placement == "everywhere"
    assert repr(ruleset.focus.metric_for("beacon")) == (
        "addressed_to_me(attribute='channel', broadcast=True)"
    )


# -- imports ---------------------------------------------------------------------


def test_valid_import_from_the_corpus(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(CORPUS)
    ruleset = load_rules("valid-importer.yaml")
    assert ruleset.files == ["valid-importer.yaml", "valid-imported-types.yaml"]
    puck = ruleset.types.object_types["puck"]
    # Attributes from both files; placement and doc from the imported one.
    assert sorted(puck.attributes) == ["carrier", "colour", "weight"]
    assert (puck.placement, puck.doc) == ("point", "a coloured puck")
    # The importer overrides puck's metric and inherits robot's.
    assert repr(ruleset.focus.metric_for("puck")) == (
        "any(metrics=(radius(distance=3.0, dims=3), "
        "concerns_within(radius=1.0, attribute='carrier', dims=2)))"
    )
    assert repr(ruleset.focus.metric_for("robot")) == "radius(distance=2.0, dims=2)"


def _write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


def test_imports_merge_types_and_metrics(tmp_path: Path) -> None:
    _write(tmp_path / "common" / "types.yaml", HEADER
           + "types: {crate: {placement: point, attributes: {owner: id}}}\n"
           + "messages: {ping: {fields: {to: id}}}\n"
           + "focus:\n  default: held_item\n  metrics:\n"
           + "    crate: {radius: 1.0}\n    robot: {radius: 2.0}\n")
    _write(tmp_path / "common" / "extra.yaml", HEADER
           + "imports: [types.yaml]\n"  # relative to common/
           + "focus:\n  metrics:\n    robot: {radius: 5.0}\n    obstacle: {radius: 0.5}\n")
    top = _write(tmp_path / "robot.yaml", HEADER
                 + "imports: [common/types.yaml, common/extra.yaml]\n"
                 + "focus:\n  metrics:\n    crate: {concerns_within: {radius: 3, "
                 + "attribute: owner}}\n")
    ruleset = load_rules(top)
    assert ruleset.files == [str(top), str(tmp_path / "common" / "types.yaml"),
                             str(tmp_path / "common" / "extra.yaml")]
    assert "crate" in ruleset.types.object_types
    assert "ping" in ruleset.types.message_types
    cfg = ruleset.focus
    assert repr(cfg.metric_for("crate")) == (
        "concerns_within(radius=3.0, attribute='owner', dims=2)"
    )
    assert repr(cfg.metric_for("robot")) == "radius(distance=5.0, dims=3)"  # later import wins
    assert repr(cfg.metric_for("obstacle")) == "radius(distance=0.5, dims=3)"
    assert repr(cfg.metric_for("home")) == "held_item()"  # default from the import


def test_imports_without_own_focus_section_keep_imported_settings(tmp_path: Path) -> None:
    _write(tmp_path / "base.yaml", HEADER
           + "focus:\n  enabled: false\n  strength: 0.5\n  metrics:\n    item: {radius: 1}\n")
    top = _write(tmp_path / "top.yaml", HEADER + "imports: [base.yaml]\n")
    cfg = load_rules(top).focus
    assert (cfg.enabled, cfg.strength, cfg.off) == (False, 0.5, True)


def test_importing_file_focus_section_keeps_imported_settings(tmp_path: Path) -> None:
    _write(tmp_path / "base.yaml", HEADER
           + "focus:\n  enabled: false\n  strength: 0.5\n  metrics:\n    item: {radius: 1}\n")
    top = _write(tmp_path / "top.yaml", HEADER + "imports: [base.yaml]\n"
                 + "focus:\n  metrics:\n    robot: {radius: 2}\n")
    cfg = load_rules(top).focus
    assert (cfg.enabled, cfg.strength) == (False, 0.5)


def test_importing_file_can_override_imported_settings(tmp_path: Path) -> None:
    _write(tmp_path / "base.yaml", HEADER + "focus:\n  enabled: false\n  strength: 0.5\n")
    top = _write(tmp_path / "top.yaml", HEADER + "imports: [base.yaml]\n"
                 + "focus:\n  enabled: true\n  strength: 1.0\n")
    cfg = load_rules(top).focus
    assert (cfg.enabled, cfg.strength) == (True, 1.0)


def test_diamond_import_is_loaded_once(tmp_path: Path) -> None:
    _write(tmp_path / "d.yaml", HEADER + "focus:\n  metrics:\n    item: {radius: 9}\n")
    _write(tmp_path / "b.yaml", HEADER + "imports: [d.yaml]\n")
    _write(tmp_path / "c.yaml", HEADER + "imports: [./d.yaml]\n")
    top = _write(tmp_path / "a.yaml", HEADER + "imports: [b.yaml, c.yaml]\n")
    ruleset = load_rules(top)
    assert [Path(f).name for f in ruleset.files] == ["a.yaml", "b.yaml", "d.yaml", "c.yaml"]
    assert repr(ruleset.focus.metric_for("item")) == "radius(distance=9.0, dims=3)"


def test_import_errors(tmp_path: Path) -> None:
    _write(tmp_path / "a.yaml", HEADER + "imports: [b.yaml]\n")
    _write(tmp_path / "b.yaml", HEADER + "imports: [c.yaml]\n")
    _write(tmp_path / "c.yaml", HEADER + "imports: [a.yaml, gone.yaml]\n")
    _write(tmp_path / "self.yaml", HEADER + "imports: [self.yaml]\n")
    with pytest.raises(ConfigError) as caught:
        load_rules(tmp_path / "a.yaml")
    (cycle, missing) = caught.value.diagnostics
    assert (cycle.code, Path(cycle.mark.path).name, cycle.mark.line, cycle.mark.col) == (
        "import-cycle", "c.yaml", 3, 11)
    assert [Path(p).name for p in cycle.message.removeprefix("import cycle: ").split(" -> ")] == [
        "a.yaml", "b.yaml", "c.yaml", "a.yaml"]
    assert (missing.code, missing.key_path, missing.mark.col) == (
        "import-missing", "imports[1]", 19)
    with pytest.raises(ConfigError) as caught:
        load_rules(tmp_path / "self.yaml")
    assert caught.value.diagnostics[0].message == (
        f"import cycle: {tmp_path / 'self.yaml'} -> {tmp_path / 'self.yaml'}")


def test_load_rules_text_imports_resolve_from_the_cwd(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _write(tmp_path / "lib.yaml", HEADER + "types: {crate: {}}\n")
    monkeypatch.chdir(tmp_path)
    ruleset = rules("imports: [lib.yaml]\nfocus:\n  metrics:\n    crate: everywhere\n")
    assert "crate" in ruleset.types.object_types
    assert ruleset.files == ["<rules>", "lib.yaml"]


# -- metrics registered in Python ----------------------------------------------------


def test_user_metric_registered_in_python_is_usable_by_name(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    fresh = MetricRegistry.with_builtins()
    # register_metric adds to the module's DEFAULT_REGISTRY: point it at a fresh one
    # so no other test sees this metric.
    monkeypatch.setattr(mapfocus.focus.metrics, "DEFAULT_REGISTRY", fresh)

    @register_metric("heavy_near", params={
        "kg": Param("float", min=0.0, doc="minimum weight"),
        "within": Param("float", 5.0, min=0.0),
    }, bound="within")
    def heavy_near(obj: WorldObject, state: RobotState, ctx: object, *, kg: float,
                   within: float) -> bool:
        return float(obj.attributes.get("weight", 0.0)) >= kg

    text = (HEADER + "types: {crate: {attributes: {weight: float}}}\n"
            "focus:\n  metrics:\n    crate: {heavy_near: 20}\n"
            "    item: {any: [{heavy_near: {kg: 1, within: 2.5}}, held_item]}\n")
    cfg = load_rules_text(text, plugins=Plugins(metrics=fresh)).focus
    metric = cfg.metric_for("crate")
    assert isinstance(metric, FunctionMetric)
    assert metric.bound() == 5.0  # the default of 'within'
    me = RobotState("r1")
    assert metric.local(WorldObject("c1", "crate", Point(0, 0), {"weight": 25.0}), me, NO_CONTEXT)
    assert not metric.local(WorldObject("c2", "crate", Point(0, 0), {"weight": 5.0}), me,
                            NO_CONTEXT)
    # Its parameters are checked like a builtin's.
    bad = HEADER + "focus:\n  metrics:\n    item: {heavy_near: {kg: -1, weigth: 2}}\n"
    with pytest.raises(ConfigError) as caught:
        load_rules_text(bad, plugins=Plugins(metrics=fresh))
    assert [(d.code, d.mark.col) for d in caught.value.diagnostics] == [
        ("param-range", 29), ("unknown-param", 33)]
    # The process-wide registry (load_rules_text's default) never saw it.
    with pytest.raises(ConfigError) as caught:
        load_rules_text(text)
    assert {d.code for d in caught.value.diagnostics} == {"unknown-metric"}


def test_a_registry_holds_only_what_was_registered() -> None:
    bare = MetricRegistry()

    @bare.function("near", params={"distance": Param("float", min=0.0)}, bound="distance")
    def near(obj: WorldObject, state: RobotState, ctx: object, *, distance: float) -> bool:
        return True

    cfg = load_rules_text(HEADER + "focus:\n  metrics:\n    item: {near: 2}\n",
                          plugins=Plugins(metrics=bare)).focus
    assert cfg.metric_for("item").bound() == 2.0
    with pytest.raises(ConfigError) as caught:
        load_rules_text(HEADER + "focus:\n  metrics:\n    item: {radius: 2}\n",
                        plugins=Plugins(metrics=bare))
    (d,) = caught.value.diagnostics
    assert (d.code, d.hint) == ("unknown-metric", None)


# -- the shipped rules --------------------------------------------------------------


def test_shipped_rules_load_with_expected_metrics_and_bounds() -> None:
    ruleset = load_rules(REPO / "rules" / "focus.yaml")
    cfg = ruleset.focus
    assert (cfg.enabled, cfg.strength) == (True, 1.0)
    assert sorted(cfg.metrics) == BUILTIN
    bounds = {t: cfg.metric_for(t).bound() for t in BUILTIN}
    assert bounds == {
        "item": None,  # any(held_item, ...): a held item is local wherever it is
        "robot": 2.0,
        "home": None,
        "obstacle": 1.0,
        "intention": None,
        "communication": None,
    }
    assert repr(cfg.metric_for("item")) == (
        "any(metrics=(held_item(), all(metrics=(radius(distance=2.5, dims=2), "
        "ttl(seconds=30.0)))))"
    )
    assert repr(cfg.metric_for("intention")) == (
        "any(metrics=(addressed_to_me(attribute='addressee', broadcast=False), "
        "concerns_within(radius=2.0, attribute='concerns', dims=2), "
        "concerns_partner(attributes=('sender', 'concerns'))))"
    )
    assert repr(cfg.metric_for("communication")) == (
        "all(metrics=(everywhere(), ttl(seconds=10.0)))"
    )
    half = cfg.with_strength(0.5)
    assert half.metric_for("robot").bound() == 4.0
    assert half.metric_for("obstacle").bound() == 2.0
    assert cfg.switched_off().off


# -- fixed bugs, kept as regression tests ---------------------------------------------


@pytest.mark.parametrize(
    "spec", ["{radius: .nan}", "{ttl: .nan}", "{fov: {angle: .nan, range: 1}}"]
)
def test_nan_parameter_is_out_of_range(spec: str) -> None:
    assert errors(HEADER + f"focus:\n  metrics:\n    item: {spec}\n")[0][0] == "param-range"


def test_default_attribute_parameter_is_checked_against_the_type() -> None:
    assert errors(HEADER + "focus:\n  metrics:\n    item: {concerns_within: 2}\n") == [
        ("unknown-attribute", 5, 12)
    ]


def test_float_version_is_rejected() -> None:
    assert errors("version: 1.0\nkind: rules\n")


def test_failed_type_declaration_does_not_cascade_into_unknown_type() -> None:
    text = (HEADER + "types:\n  puck:\n    attributes: {colour: colour}\n"
            "focus:\n  metrics:\n    puck: {radius: 1}\n")
    assert errors(text) == [("enum", 5, 26)]


def test_version_string_is_a_type_error() -> None:
    with pytest.raises(ConfigError) as caught:
        load_rules_text('version: "1"\nkind: rules\n')
    (d,) = caught.value.diagnostics
    assert (d.code, d.mark.line, d.mark.col, d.message) == (
        "type", 1, 10, "expected the format version as an integer, got str '1'")
