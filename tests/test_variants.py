"""The item-metric variants of sweep V (issue 16) change the item metric and nothing else.

scenarios/variants/foraging-item-*.yaml are the shipped scenario with another
rule file; rules/variants/item-*.yaml import the shipped rules and replace the
``item`` metric. What the sweep compares must differ only in what
docs/experiments.md declares.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from mapfocus.lang.rules import load_rules
from mapfocus.lang.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
#: Variant -> (item radius m, item ttl s), as declared for sweep V.
VARIANTS = {"camera": (3.0, 30.0), "long": (5.0, 120.0)}


def _body(path: Path) -> list[str]:
    """The file's lines, without comments and the lines a variant may change."""
    return [ln for ln in path.read_text(encoding="utf-8").splitlines()
            if not ln.startswith("#") and not ln.startswith(("name:", "rules:"))]


@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_variant_scenario_is_the_shipped_one_but_for_its_rules(variant: str) -> None:
    path = ROOT / "scenarios" / "variants" / f"foraging-item-{variant}.yaml"
    assert _body(path) == _body(ROOT / "scenarios" / "foraging.yaml")
    sc = load_scenario(path)
    assert sc.name == f"foraging-item-{variant}"
    assert Path(sc.rules) == ROOT / "rules" / "variants" / f"item-{variant}.yaml"


@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_variant_rules_change_the_item_metric_only(variant: str) -> None:
    shipped = load_rules(ROOT / "rules" / "foraging.yaml")
    rules = load_rules(ROOT / "rules" / "variants" / f"item-{variant}.yaml")
    radius, ttl = VARIANTS[variant]
    held, both = rules.focus.metrics["item"].metrics
    assert repr(held) == "held_item()"
    assert [repr(m) for m in both.metrics] == [f"radius(distance={radius}, dims=2)",
                                               f"ttl(seconds={ttl})"]
    assert {k: repr(v) for k, v in rules.focus.metrics.items() if k != "item"} == {
        k: repr(v) for k, v in shipped.focus.metrics.items() if k != "item"}
    assert rules.conditions.keys() == shipped.conditions.keys()
    assert (rules.focus.enabled, rules.focus.strength) == (shipped.focus.enabled,
                                                           shipped.focus.strength)
