"""The ``focus:`` section of rule files (:mod:`mapfocus.lang.focusspec`).

What a section builds (a :class:`~mapfocus.focus.config.FocusConfig` whose
metrics are checked by their ``repr``, ``name(param=value, ...)``), what
it inherits from imported files, and every error code the module
documents, each with its position and key path.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from mapfocus.diagnostics import Diagnostic, Diagnostics
from mapfocus.focus.config import FocusConfig
from mapfocus.focus.metrics import EverywhereMetric, MetricRegistry, Param, Radius
from mapfocus.lang.focusspec import FOCUS_JSON_SCHEMA, parse_focus, parse_metric
from mapfocus.lang.rules import builtin_types
from mapfocus.lang.schema import INVALID
from mapfocus.lang.yamlsource import MapNode, load_yaml_text
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import Point
from mapfocus.model.worldobject import WorldObject

#: The example of the module's docstring.
EXAMPLE = """\
focus:
  enabled: true
  strength: 1.0
  default: everywhere
  metrics:
    item: {radius: 1.5}
    robot: {radius: {distance: 2.0, dims: 2}}
    communication: everywhere
    intention:
      any:
        - addressed_to_me
        - concerns_within: {radius: 2.0}
        - concerns_partner
"""


def focus(text: str, *, base: FocusConfig | None = None,
          registry: MetricRegistry | None = None
          ) -> tuple[FocusConfig | object, list[Diagnostic]]:
    """Parse the ``focus:`` of the YAML ``text`` (file ``rules.yaml``)."""
    root = load_yaml_text(text, name="rules.yaml")
    assert isinstance(root, MapNode)
    node = root.get("focus")
    assert node is not None
    sink = Diagnostics()
    kwargs = {} if registry is None else {"registry": registry}
    return parse_focus(node, sink, types=builtin_types(), base=base, **kwargs), sink.items


def metrics_of(section: str) -> dict[str, str]:
    """``repr`` of each metric a valid ``metrics:`` body builds."""
    built, problems = focus("focus:\n  metrics:\n" + section)
    assert problems == [], [d.format() for d in problems]
    assert isinstance(built, FocusConfig)
    return {t: repr(m) for t, m in built.metrics.items()}


def problem(section: str) -> Diagnostic:
    """The one diagnostic of an invalid ``focus:`` body (the result must be INVALID)."""
    built, problems = focus("focus:\n" + section)
    assert built is INVALID
    assert len(problems) == 1, [d.format() for d in problems]
    return problems[0]


# -- what a section builds ---------------------------------------------------------------


def test_the_documented_example_builds_its_metrics() -> None:
    built, problems = focus(EXAMPLE)
    assert problems == [] and isinstance(built, FocusConfig)
    assert (built.enabled, built.strength) == (True, 1.0)
    assert isinstance(built.default, EverywhereMetric)
    got = {t: repr(m) for t, m in built.metrics.items()}
    assert got == {
        "item": "radius(distance=1.5, dims=3)",
        "robot": "radius(distance=2.0, dims=2)",
        "communication": "everywhere()",
        "intention": "any(metrics=(addressed_to_me(attribute='addressee', broadcast=True), "
                     "concerns_within(radius=2.0, attribute='concerns', dims=2), "
                     "concerns_partner(attributes=('sender', 'concerns'))))",
    }


def test_the_built_metrics_decide_locality() -> None:
    built, _ = focus(EXAMPLE)
    assert isinstance(built, FocusConfig)
    me = RobotState("r1", Point(0.0, 0.0))
    near, far = (WorldObject(i, "item", Point(x, 0.0)) for i, x in (("a", 1.4), ("b", 1.6)))
    assert built.is_local(near, me) and not built.is_local(far, me)


def test_an_empty_section_is_focus_on_at_full_strength_with_everywhere_as_default() -> None:
    built, problems = focus("focus: {}\n")
    assert problems == [] and isinstance(built, FocusConfig)
    assert (built.enabled, built.strength, dict(built.metrics)) == (True, 1.0, {})
    assert isinstance(built.default, EverywhereMetric)


def test_enabled_false_is_the_control_condition() -> None:
    built, _ = focus("focus: {enabled: false, metrics: {item: {radius: 0.1}}}\n")
    assert isinstance(built, FocusConfig) and built.off
    far = WorldObject("i", "item", Point(50.0, 0.0))
    assert built.is_local(far, RobotState("r1", Point(0.0, 0.0)))  # IsLocal always true


@pytest.mark.parametrize(("spec", "expected"), [
    ("{radius: 2}", "radius(distance=2.0, dims=3)"),            # an int is a float
    ("{radius: {distance: 2, dims: 2}}", "radius(distance=2.0, dims=2)"),
    ("{concerns_within: 3.0}", "concerns_within(radius=3.0, attribute='concerns', dims=2)"),
    ("{ttl: 4}", "ttl(seconds=4.0)"),
    ("{fov: {angle: 90, range: 3}}", None),                       # named, several
    ("held_item", "held_item()"),
    ("{not: held_item}", "not(metric=held_item())"),
    ("{not: {radius: 1}}", "not(metric=radius(distance=1.0, dims=3))"),  # the metric itself
    ("{all: [held_item, {radius: 1}]}",
     "all(metrics=(held_item(), radius(distance=1.0, dims=3)))"),
])
def test_a_metric_is_a_name_or_one_name_with_its_parameters(spec: str,
                                                           expected: str | None) -> None:
    got = metrics_of(f"    intention: {spec}\n")["intention"]
    if expected is None:
        assert got.startswith("fov(")
    else:
        assert got == expected


def test_the_default_metric_applies_to_types_not_listed() -> None:
    built, _ = focus("focus: {default: {radius: 1.0}, metrics: {item: everywhere}}\n")
    assert isinstance(built, FocusConfig)
    me = RobotState("r1", Point(0.0, 0.0))
    assert not built.is_local(WorldObject("r2", "robot", Point(5.0, 0.0)), me)
    assert built.is_local(WorldObject("i", "item", Point(5.0, 0.0)), me)


# Thousandths: their repr has a decimal point (the YAML loader reads ``1e-05``,
# without one, as a string).
@given(st.integers(0, 10**9).map(lambda n: n / 1000))
def test_any_non_negative_radius_is_kept_exactly(distance: float) -> None:
    assert metrics_of(f"    item: {{radius: {distance!r}}}\n") == {
        "item": f"radius(distance={distance!r}, dims=3)"}


def test_parameters_reach_a_registered_metric_as_their_kinds() -> None:
    """A float written as an integer arrives as a float; an int stays an int."""
    registry = MetricRegistry()
    received: list[dict[str, object]] = []

    @registry.function("near_x", params={"x": Param("float", min=0.0), "n": Param("int", 1)})
    def near_x(obj: WorldObject, state: RobotState, ctx: object, **params: object) -> bool:
        received.append(params)
        return True

    built, problems = focus("focus: {metrics: {item: {near_x: {x: 2, n: 3}}}}\n",
                            registry=registry)
    assert problems == [] and isinstance(built, FocusConfig)
    assert built.is_local(WorldObject("i", "item", Point(0.0, 0.0)),
                          RobotState("r1", Point(0.0, 0.0)))
    [params] = received
    assert params == {"x": 2.0, "n": 3}
    assert type(params["x"]) is float and type(params["n"]) is int


# -- imports: the section overrides what it inherits -------------------------------------------


BASE = FocusConfig(metrics={"item": Radius(1.0), "robot": Radius(4.0)},
                   default=Radius(9.0), enabled=False, strength=0.5)


def test_an_importing_section_overrides_only_what_it_says() -> None:
    built, problems = focus("focus:\n  metrics:\n    robot: {radius: 2.0}\n", base=BASE)
    assert problems == [] and isinstance(built, FocusConfig)
    assert {t: repr(m) for t, m in built.metrics.items()} == {
        "item": "radius(distance=1.0, dims=3)", "robot": "radius(distance=2.0, dims=3)"}
    assert repr(built.default) == "radius(distance=9.0, dims=3)"
    assert (built.enabled, built.strength) == (False, 0.5)  # inherited, not the defaults
    assert repr(BASE.metrics["robot"]) == "radius(distance=4.0, dims=3)"  # base untouched


def test_settings_and_default_given_in_the_section_win_over_the_imported_ones() -> None:
    built, _ = focus("focus: {enabled: true, strength: 0.25, default: everywhere}\n", base=BASE)
    assert isinstance(built, FocusConfig)
    assert (built.enabled, built.strength) == (True, 0.25)
    assert isinstance(built.default, EverywhereMetric)


# -- every problem, with where and why ---------------------------------------------------------


def test_an_unknown_metric_is_located_and_a_close_name_suggested() -> None:
    d = problem("  metrics:\n    item: {raduis: 1.5}\n")
    assert (d.code, str(d.mark), d.key_path) == ("unknown-metric", "rules.yaml:3:12",
                                                 "focus.metrics.item.raduis")
    assert d.message == "unknown metric 'raduis'" and d.hint is not None and "radius" in d.hint


@pytest.mark.parametrize("spec", ["[radius]", "{radius: 1, ttl: 2}", "{}", "3"])
def test_a_metric_that_is_neither_a_name_nor_one_mapping_is_a_form_error(spec: str) -> None:
    d = problem(f"  metrics:\n    item: {spec}\n")
    assert (d.code, d.key_path) == ("metric-form", "focus.metrics.item")


def test_a_misspelt_parameter_is_suggested_and_not_also_reported_missing() -> None:
    d = problem("  metrics:\n    item: {radius: {distanse: 2.0}}\n")
    assert (d.code, d.key_path) == ("unknown-param", "focus.metrics.item.radius.distanse")
    assert d.message == "metric 'radius' has no parameter 'distanse'"
    assert d.hint is not None and "distance" in d.hint
    assert str(d.mark) == "rules.yaml:3:21"  # at the misspelt key


def test_a_required_parameter_left_out_is_missing() -> None:
    d = problem("  metrics:\n    item: {radius: {dims: 2}}\n")
    assert (d.code, d.key_path) == ("missing-param", "focus.metrics.item.radius.distance")
    assert d.message == "metric 'radius' needs parameter 'distance' (float)"


def test_a_metric_without_parameters_refuses_some() -> None:
    d = problem("  metrics:\n    communication: {everywhere: 1}\n")
    assert (d.code, d.message) == ("unknown-param", "metric 'everywhere' takes no parameters")


@pytest.mark.parametrize(("spec", "message"), [
    ("{radius: far}", "expected float, got 'far'"),
    ("{radius: true}", "expected float, got True"),          # a bool is not a number
    ("{radius: {distance: 1, dims: 2.5}}", "expected int, got 2.5"),
    ("{addressed_to_me: {broadcast: 1}}", "expected bool, got 1"),
    ("{radius: [1, 2]}", "expected float, got a collection"),
    ("{any: []}", "expected a non-empty list (metrics)"),
    ("{behaviour_in: wander}", "expected a non-empty list (strs)"),
])
def test_a_parameter_of_the_wrong_kind_is_a_type_error(spec: str, message: str) -> None:
    d = problem(f"  metrics:\n    intention: {spec}\n")
    assert (d.code, d.message) == ("param-type", message)


@pytest.mark.parametrize(("spec", "message"), [
    ("{radius: -1}", "expected float >= 0, got -1"),
    ("{radius: {distance: 1, dims: 4}}", "expected int in [2, 3], got 4"),
    ("{radius: .nan}", "expected a finite float >= 0, got nan"),
    ("{radius: .inf}", "expected a finite float >= 0, got inf"),
])
def test_a_parameter_out_of_its_range_is_a_range_error(spec: str, message: str) -> None:
    d = problem(f"  metrics:\n    item: {spec}\n")
    assert (d.code, d.message) == ("param-range", message)


def test_an_undeclared_object_type_is_unknown() -> None:
    d = problem("  metrics:\n    itme: {radius: 1}\n")
    assert (d.code, d.key_path, str(d.mark)) == ("unknown-type", "focus.metrics.itme",
                                                 "rules.yaml:3:5")
    assert d.hint is not None and "item" in d.hint


def test_an_attribute_the_type_does_not_declare_is_unknown() -> None:
    d = problem("  metrics:\n    intention: {addressed_to_me: {attribute: whom}}\n")
    assert (d.code, d.message) == ("unknown-attribute", "type 'intention' has no attribute 'whom'")


def test_a_defaulted_attribute_must_exist_on_the_type_too() -> None:
    # addressed_to_me reads 'addressee' unless told otherwise; items have no addressee.
    d = problem("  metrics:\n    item: addressed_to_me\n")
    assert d.code == "unknown-attribute"
    assert "reads attribute 'addressee' (its default 'attribute')" in d.message
    assert d.hint is not None and "types.item.attributes" in d.hint


def test_the_section_refuses_unknown_keys_and_bad_settings() -> None:
    d = problem("  enabeld: false\n")
    assert (d.code, d.key_path) == ("unknown-key", "focus.enabeld")
    assert d.hint is not None and "enabled" in d.hint
    d = problem("  strength: 1.5\n")
    assert d.key_path == "focus.strength"


@pytest.mark.parametrize(("text", "key_path"), [
    ("focus: [item]\n", "focus"),
    ("focus: {metrics: [item]}\n", "focus.metrics"),
])
def test_a_section_or_metric_table_that_is_not_a_mapping_is_a_type_error(
        text: str, key_path: str) -> None:
    built, problems = focus(text)
    assert built is INVALID
    assert [(d.code, d.key_path) for d in problems] == [("type", key_path)]


def test_every_problem_of_a_section_is_reported_at_once() -> None:
    built, problems = focus("focus:\n  strenght: 1\n  metrics:\n    itme: {radius: 1}\n"
                            "    robot: {radius: -2}\n    item: {raduis: 1}\n")
    assert built is INVALID
    assert [d.code for d in problems] == ["unknown-key", "unknown-type", "param-range",
                                          "unknown-metric"]
    assert [d.mark.line for d in problems] == [2, 4, 5, 6]


def test_parse_metric_alone_checks_no_attributes_without_a_type() -> None:
    root = load_yaml_text("m: {addressed_to_me: {attribute: whom}}\n", name="x.yaml")
    assert isinstance(root, MapNode)
    node = root.get("m")
    assert node is not None
    sink = Diagnostics()
    built = parse_metric(node, sink, key_path="m")
    assert sink.items == []
    assert repr(built) == "addressed_to_me(attribute='whom', broadcast=True)"


# -- the JSON Schema, for editors -----------------------------------------------------------------


def test_the_json_schema_accepts_the_example_and_refuses_unknown_keys() -> None:
    jsonschema = pytest.importorskip("jsonschema")
    import yaml

    doc = yaml.safe_load(EXAMPLE)["focus"]
    jsonschema.validate(doc, FOCUS_JSON_SCHEMA)
    for bad in ({**doc, "enabeld": True}, {**doc, "strength": 2},
                {"metrics": {"item": {"radius": 1, "ttl": 2}}}):
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate(bad, FOCUS_JSON_SCHEMA)
    assert math.isclose(FOCUS_JSON_SCHEMA["properties"]["strength"]["maximum"], 1)
