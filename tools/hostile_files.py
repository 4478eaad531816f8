"""Write the hostile-files table of issue 13: ``tests/data/hostile/*.yaml``.

Each case is a rule, behaviour or scenario file that a hostile but realistic
user could write: every file case named in issue 13, and well over a hundred
more (extremes, wrong types, NaN and infinities, huge lists, deep nesting,
unicode, empty files, binary junk, anchors and alias bombs, duplicate keys,
wrong ``kind``, mismatched versions, ...). ``tests/test_hostile_files.py``
runs each through ``mapfocus validate`` (and ``mapfocus run`` when it
validates) and keeps their diagnostics in ``tests/data/hostile/expected.txt``.

Most scenarios are a small base scenario with one thing changed, running the
tiny rule set ``_min-rules.yaml`` (one behaviour: wander), so that checking
the table stays fast; the cases that are about the shipped rules name them.
The files are generated, deterministically (junk bytes from a fixed seed), so
that the table's intent is readable in one place; run this from the
repository's root after changing it::

    python3 tools/hostile_files.py
"""

from __future__ import annotations

import random
import sys
from pathlib import Path

__all__ = ["CASES", "main"]

OUT = Path(__file__).resolve().parent.parent / "tests" / "data" / "hostile"

BASE = """\
version: 1
kind: scenario
name: hostile
rules: _min-rules.yaml
seed: 1
time_limit: 10
dt: 0.05
arena: {size: [6, 6], home: {corner: sw, size: 1.5}}
items: {count: 3, radius: 0.1}
task: {support_radius: 1.2}
focus: {enabled: true, strength: 1.0}
radio: {range: null, latency: 0.05, loss: 0.0, bandwidth: 20}
robot_types:
  bot:
    radius: 0.15
    mass: 5.0
    max_speed: 0.5
    sensors:
      gps: {period: 0.1, noise: 0.0}
      range: {count: 8, range: 1.0, period: 0.05, noise: 0.0}
      camera: {fov: 120, range: 3.0, period: 0.2, latency: 0.2}
    control: {decide: 0.1, tick: 0.1, focus: 0.1}
team: {size: 2, mix: [bot]}
"""

RULES = """\
version: 1
kind: rules
imports: [_min-behaviours.yaml]
focus:
  metrics:
    item: {radius: {distance: 2.0, dims: 2}}
conditions:
  idle: "me.holding == none"
selector:
  initial: searching
  states:
    searching:
      rules:
        - {when: idle, run: Wander}
        - {run: Wander}
      final: true
"""

BEHAVIOURS = """\
version: 1
kind: behaviours
llb:
  Wander:
    doc: move at random
    action: wander
    with: {speed: 0.3, turn_every: 6.0}
"""

#: name -> file contents (str, or bytes for what is not text).
CASES: dict[str, str | bytes] = {}


def sc(name: str, old: str, new: str) -> None:
    """A scenario case: the base with ``old`` (found exactly once) replaced."""
    assert BASE.count(old) == 1, (name, old)
    CASES[f"sc-{name}.yaml"] = BASE.replace(old, new)


def ru(name: str, old: str, new: str) -> None:
    """A rule-file case: the base rules with ``old`` replaced."""
    assert RULES.count(old) == 1, (name, old)
    CASES[f"ru-{name}.yaml"] = RULES.replace(old, new)


def be(name: str, old: str, new: str) -> None:
    """A behaviour-file case: the base behaviours with ``old`` replaced."""
    assert BEHAVIOURS.count(old) == 1, (name, old)
    CASES[f"be-{name}.yaml"] = BEHAVIOURS.replace(old, new)


def raw(name: str, text: str | bytes) -> None:
    CASES[f"raw-{name}.yaml"] = text


def issue_cases() -> None:
    """Every file case named in issue 13 ("Files that validate and then break
    run", YAML numbers, GPS noise)."""
    sc("issue-gps-period-1e-9", "gps: {period: 0.1,", "gps: {period: 1e-9,")
    sc("issue-range-period-1e-9", "range: 1.0, period: 0.05,", "range: 1.0, period: 0.000000001,")
    sc("issue-camera-period-1e-10", "range: 3.0, period: 0.2,", "range: 3.0, period: 1e-10,")
    sc("issue-camera-range-inf", "range: 3.0, period", "range: .inf, period")
    ru("issue-radius-inf", "distance: 2.0", "distance: .inf")
    ru("issue-fov-range-inf", "{radius: {distance: 2.0, dims: 2}}",
       "{fov: {angle: 90, range: .inf}}")
    sc("issue-500-robots", "size: 2, mix", "size: 500, mix")
    sc("issue-900-items", "count: 3, radius", "count: 900, radius")
    CASES["sc-issue-4-robots-in-0.6m-arena.yaml"] = BASE.replace(
        "arena: {size: [6, 6], home: {corner: sw, size: 1.5}}",
        "arena: {size: [0.6, 0.6], home: {corner: sw, size: 0.1}}").replace(
        "count: 3, radius", "count: 0, radius").replace("size: 2, mix", "size: 4, mix")
    sc("issue-robot-radius-4m", "radius: 0.15", "radius: 4.0")
    # (900 items in the shipped 10 x 10 m arena: tests/test_issue13_files.py, 4 s.)
    CASES["ru-issue-no-selector.yaml"] = RULES.split("conditions:")[0]
    sc("issue-rules-without-selector", "rules: _min-rules.yaml", "rules: ru-issue-no-selector.yaml")
    sc("issue-one-robot-team", "size: 2, mix", "size: 1, mix")
    sc("issue-gps-noise-1e300", "gps: {period: 0.1, noise: 0.0}",
       "gps: {period: 0.1, noise: 1e300}")
    sc("issue-range-noise-inf", "period: 0.05, noise: 0.0", "period: 0.05, noise: .inf")
    sc("issue-yaml-float-1e3", "time_limit: 10", "time_limit: 1e3")
    sc("issue-yaml-1_000", "seed: 1", "seed: 1_000")
    sc("issue-yaml-0x10", "seed: 1", "seed: 0x10")
    sc("issue-yaml-0b101", "seed: 1", "seed: 0b101")
    sc("issue-yaml-017", "seed: 1", "seed: 017")
    sc("issue-yaml-sexagesimal", "time_limit: 10", "time_limit: 1:30")
    sc("issue-yaml-nan", "dt: 0.05", "dt: .nan")
    sc("issue-yaml-minus-inf", "loss: 0.0", "loss: -.inf")
    sc("issue-yaml-yes", "enabled: true", "enabled: yes")


def text_cases() -> None:
    """Files that are hardly YAML documents at all."""
    rng = random.Random(13)
    raw("empty", "")
    raw("only-comments", "# nothing here\n# at all\n")
    raw("only-whitespace", "   \n\n\t\n")
    raw("bom-only", b"\xef\xbb\xbf")
    raw("binary-junk", bytes(rng.randrange(256) for _ in range(600)))
    raw("nul-bytes", b"version: 1\x00\nkind: rules\n")
    raw("latin1", "name: caf\xe9\nversion: 1\n".encode("latin-1"))
    raw("utf16", "version: 1\nkind: rules\n".encode("utf-16"))
    raw("control-chars", "version: 1\nkind: rules\x07\n")
    raw("png-header", b"\x89PNG\r\n\x1a\n" + bytes(rng.randrange(256) for _ in range(64)))
    raw("gzip-header", b"\x1f\x8b\x08\x00" + bytes(rng.randrange(256) for _ in range(64)))
    raw("long-scalar", "version: 1\nkind: rules\ndoc: " + "x" * 70_000 + "\n")
    raw("deep-flow", "version: 1\nkind: rules\nfocus: " + "[" * 200 + "]" * 200 + "\n")
    raw("deep-block", "version: 1\nkind: rules\n" + "".join(
        "  " * i + f"k{i}:\n" for i in range(80)) + "  " * 80 + "v\n")
    # (A file over the size limit (1 MiB) is made by
    # the test itself, not stored: tests/test_hostile_files.py GENERATED.)
    raw("long-list", "version: 1\nkind: rules\nextras: [" + ", ".join(["a"] * 5000) + "]\n")
    bomb = "a: &a [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"{c}: &{c} [{', '.join([f'*{p}'] * 10)}]\n"
        for p, c in zip("abcdefgh", "bcdefghi", strict=True))
    raw("alias-bomb", bomb)
    raw("node-limit-aliases", "a: &a [" + ", ".join(["x"] * 1100) + "]\nb: ["
        + ", ".join(["*a"] * 99) + "]\n")
    raw("many-aliases", "a: &a 1\nb: [" + ", ".join(["*a"] * 150) + "]\n")
    raw("undefined-alias", "version: 1\nkind: rules\nfocus: *nowhere\n")
    raw("recursive-alias", "version: 1\nkind: rules\nfocus: &f {metrics: *f}\n")
    raw("anchor-redefined", "version: 1\nkind: rules\na: &x 1\nb: &x 2\n")
    raw("duplicate-top-key", "version: 1\nkind: rules\nkind: rules\n")
    raw("duplicate-nested-key", RULES.replace("  initial: searching\n",
                                              "  initial: searching\n  initial: searching\n"))
    raw("merge-key", "version: 1\nkind: rules\nbase: &b {enabled: true}\nfocus: {<<: *b}\n")
    raw("python-tag", "version: 1\nkind: !!python/object:os.system rules\n")
    raw("binary-tag", "version: 1\nkind: rules\ndoc: !!binary aGVsbG8=\n")
    raw("custom-tag", "version: 1\nkind: !rules rules\n")
    raw("set-tag", "version: 1\nkind: rules\nfocus: !!set {a, b}\n")
    raw("timestamp", "version: 2024-01-31\nkind: rules\n")
    raw("multi-doc", "version: 1\nkind: rules\n---\nversion: 1\nkind: rules\n")
    raw("tab-indent", "version: 1\nkind: rules\nfocus:\n\tenabled: true\n")
    raw("unclosed-flow", "version: 1\nkind: rules\nfocus: {enabled: true\n")
    raw("unclosed-quote", "version: 1\nkind: rules\ndoc: \"never ends\n")
    raw("int-key", "version: 1\nkind: rules\n1: one\n")
    raw("null-key", "version: 1\nkind: rules\n~: nothing\n")
    raw("list-key", "version: 1\nkind: rules\n? [a, b]\n: c\n")
    raw("float-key", "version: 1\nkind: rules\n1e3: thousand\n")
    raw("top-level-list", "- version: 1\n- kind: rules\n")
    raw("top-level-scalar", "just a sentence\n")
    raw("top-level-null", "~\n")
    raw("top-level-number", "1e3\n")
    raw("crlf", "version: 1\r\nkind: rules\r\nfocus: {enabled: true}\r\n")
    raw("old-mac-cr", "version: 1\rkind: rules\r")
    raw("unicode-keys", "version: 1\nkind: rules\nf\u00f6cus: {enabled: true}\n")
    raw("emoji-kind", "version: 1\nkind: \U0001f916\n")
    raw("rtl-override", "version: 1\nkind: rules\u202e\n")
    raw("zero-width", "version: 1\nkind: ru\u200bles\n")


def header_cases() -> None:
    """Wrong kinds and versions."""
    for name, kind in [("rule", "rule"), ("scenarios", "scenarios"), ("capital", "Scenario"),
                       ("number", "42"), ("null", "null"), ("list", "[rules]"),
                       ("mapping", "{a: 1}"), ("empty-string", "''"), ("behaviour", "behaviour"),
                       ("true", "true")]:
        raw(f"kind-{name}", f"version: 1\nkind: {kind}\n")
    raw("kind-missing", "version: 1\nfocus: {enabled: true}\n")
    for name, version in [("2", "2"), ("0", "0"), ("string", "'1'"), ("float", "1.0"),
                          ("negative", "-1"), ("huge", "99999999999999999999999"),
                          ("inf", ".inf"), ("list", "[1]"), ("null", "~"), ("1e0", "1e0")]:
        raw(f"version-{name}", f"version: {version}\nkind: rules\n")
    raw("version-missing", "kind: rules\n")
    sc("version-2", "version: 1", "version: 2")
    sc("kind-behaviours", "kind: scenario", "kind: behaviours")
    ru("kind-scenario", "kind: rules", "kind: scenario")
    be("kind-rules", "kind: behaviours", "kind: rules")


def scenario_cases() -> None:
    """Extremes and wrong types in a scenario."""
    sc("valid", "name: hostile", "name: hostile")
    sc("name-unicode", "name: hostile",
       "name: \"\u30ed\u30dc\u30c3\u30c8 \U0001f916 \u05e9\u05dc\u05d5\u05dd\"")
    sc("name-number", "name: hostile", "name: 42")
    sc("rules-missing", "rules: _min-rules.yaml", "rules: no-such-file.yaml")
    sc("rules-directory", "rules: _min-rules.yaml", "rules: .")
    sc("rules-dev-null", "rules: _min-rules.yaml", "rules: /dev/null")
    sc("rules-itself", "rules: _min-rules.yaml", "rules: sc-rules-itself.yaml")
    sc("rules-binary", "rules: _min-rules.yaml", "rules: raw-binary-junk.yaml")
    sc("rules-behaviours-file", "rules: _min-rules.yaml", "rules: _min-behaviours.yaml")
    sc("rules-escape", "rules: _min-rules.yaml",
       "rules: ../../../../../../../etc/mapfocus-no-such-file")
    sc("rules-empty-string", "rules: _min-rules.yaml", "rules: ''")
    sc("rules-list", "rules: _min-rules.yaml", "rules: [_min-rules.yaml]")
    sc("rules-null", "rules: _min-rules.yaml", "rules: ~")
    for name, value in [("negative", "-1"), ("2-64", str(2 ** 64)), ("float", "1.5"),
                        ("string", "'1'"), ("bool", "true"), ("list", "[1]"), ("inf", ".inf")]:
        sc(f"seed-{name}", "seed: 1", f"seed: {value}")
    for name, value in [("zero", "0"), ("negative", "-5"), ("inf", ".inf"), ("nan", ".nan"),
                        ("huge", "1e308"), ("null", "~"), ("string", "ten")]:
        sc(f"time-limit-{name}", "time_limit: 10", f"time_limit: {value}")
    for name, value in [("zero", "0"), ("tiny", "1e-300"), ("just-over", "0.2000001"),
                        ("negative", "-0.05"), ("below-1ms", "0.0005"), ("string", "fast")]:
        sc(f"dt-{name}", "dt: 0.05", f"dt: {value}")
    for name, value in [("zero", "[0, 0]"), ("huge", "[1e308, 1e308]"), ("inf", "[.inf, 6]"),
                        ("one-number", "[6]"), ("three-numbers", "[6, 6, 6]"),
                        ("string", "'6x6'"), ("negative", "[-6, 6]"), ("nan", "[.nan, 6]"),
                        ("nested", "[[6], [6]]")]:
        sc(f"arena-size-{name}", "size: [6, 6]", f"size: {value}")
    sc("arena-large", "arena: {size: [6, 6], home: {corner: sw, size: 1.5}}",
       "arena: {size: [2000, 2000], home: {corner: sw, size: 1.5}}")
    sc("home-corner-center", "corner: sw", "corner: center")
    sc("home-size-zero", "corner: sw, size: 1.5", "corner: sw, size: 0")
    sc("home-size-arena", "corner: sw, size: 1.5", "corner: sw, size: 6")
    for name, value in [("negative", "-1"), ("float", "2.5"), ("billion", "1000000000"),
                        ("string", "lots"), ("zero", "0")]:
        sc(f"items-count-{name}", "count: 3, radius", f"count: {value}, radius")
    sc("items-radius-tiny", "radius: 0.1}", "radius: 1e-300}")
    sc("items-radius-huge", "radius: 0.1}", "radius: 1e300}")
    sc("items-positions-nan", "items: {count: 3, radius: 0.1}",
       "items: {radius: 0.1, positions: [[.nan, 1], [2, 2], [3, 3]]}")
    sc("items-positions-outside", "items: {count: 3, radius: 0.1}",
       "items: {radius: 0.1, positions: [[100, 1], [2, 2], [3, 3]]}")
    sc("items-positions-mismatch", "items: {count: 3, radius: 0.1}",
       "items: {count: 5, radius: 0.1, positions: [[4, 4]]}")
    sc("items-positions-many", "items: {count: 3, radius: 0.1}",
       "items: {radius: 0.01, positions: ["
       + ", ".join(f"[{2 + (k % 20) * 0.1:.1f}, {2 + (k // 20) * 0.1:.1f}]" for k in range(300))
       + "]}")
    sc("task-supporters-zero", "task: {support_radius: 1.2}", "task: {supporters: 0}")
    sc("task-supporters-many", "task: {support_radius: 1.2}", "task: {supporters: 100}")
    sc("task-support-radius-inf", "support_radius: 1.2", "support_radius: .inf")
    sc("task-unknown-message", "task: {support_radius: 1.2}", "task: {opened_by: telepathy}")
    sc("focus-strength-subnormal", "strength: 1.0", "strength: 1e-320")
    sc("focus-strength-two", "strength: 1.0", "strength: 2")
    sc("focus-enabled-string", "enabled: true", "enabled: 'true'")
    sc("radio-latency-huge", "latency: 0.05, loss", "latency: 1e300, loss")
    sc("radio-loss-one", "loss: 0.0", "loss: 1")
    sc("radio-bandwidth-tiny", "bandwidth: 20}", "bandwidth: 1e-300}")
    sc("robot-types-empty", "robot_types:\n  bot:", "robot_types: {}\n  bot:")
    sc("robot-type-unicode-name", "  bot:\n", "  r\u00f6bot:\n")
    sc("robot-radius-tiny", "radius: 0.15", "radius: 1e-9")
    sc("robot-speed-huge", "max_speed: 0.5", "max_speed: 1e300")
    sc("robot-speed-zero", "max_speed: 0.5", "max_speed: 0")
    sc("robot-avoidance-huge", "max_speed: 0.5", "max_speed: 0.5\n    avoidance: 1e300")
    sc("gps-period-inf", "gps: {period: 0.1,", "gps: {period: .inf,")
    sc("gps-period-huge", "gps: {period: 0.1,", "gps: {period: 1e300,")
    sc("range-count-huge", "count: 8, range", "count: 100000000, range")
    sc("range-count-zero", "count: 8, range", "count: 0, range")
    sc("range-range-huge", "count: 8, range: 1.0", "count: 8, range: 1e300")
    sc("camera-fov-zero", "fov: 120", "fov: 0")
    sc("camera-fov-720", "fov: 120", "fov: 720")
    sc("camera-latency-huge", "latency: 0.2}", "latency: 1e300}")
    sc("camera-none", "      camera: {fov: 120, range: 3.0, period: 0.2, latency: 0.2}\n",
       "      camera: none\n")
    sc("camera-forget-unknown", "latency: 0.2}", "latency: 0.2, forget: [ghost]}")
    sc("sensors-list", "    sensors:\n", "    sensors: []\n    unused:\n")
    sc("control-huge", "decide: 0.1", "decide: 1e300")
    sc("control-not-a-step", "decide: 0.1", "decide: 0.07")
    sc("team-size-zero", "size: 2, mix", "size: 0, mix")
    sc("team-size-negative", "size: 2, mix", "size: -1, mix")
    sc("team-size-100000", "size: 2, mix", "size: 100000, mix")
    sc("team-mix-unknown", "mix: [bot]", "mix: [robot]")
    sc("team-mix-empty", "mix: [bot]", "mix: []")
    sc("team-members-duplicate", "team: {size: 2, mix: [bot]}",
       "team:\n  members:\n    - {id: r1, type: bot}\n    - {id: r1, type: bot}")
    sc("team-members-inf-position", "team: {size: 2, mix: [bot]}",
       "team:\n  members:\n    - {id: a, type: bot, position: [.inf, 1]}\n    - {id: b, type: bot}")
    sc("team-members-nan-heading", "team: {size: 2, mix: [bot]}",
       "team:\n  members:\n    - {id: a, type: bot, heading: .nan}\n    - {id: b, type: bot}")
    sc("team-both-forms", "team: {size: 2, mix: [bot]}",
       "team: {size: 2, mix: [bot], members: [{id: a, type: bot}]}")
    sc("ablation-unknown-type", "team: {size", "ablation: {focus_exempt: [ghost]}\nteam: {size")
    sc("ablation-string", "team: {size", "ablation: {focus_exempt: item}\nteam: {size")
    sc("faults-not-a-mapping", "team: {size", "faults: 42\nteam: {size")
    sc("unknown-top-key", "team: {size", "teem: {}\nteam: {size")
    sc("duplicate-robot-type", "robot_types:\n", "robot_types:\n  bot: {}\n")


def rules_cases() -> None:
    """Rule files: metrics, conditions, selector, imports."""
    ru("valid", "kind: rules", "kind: rules")
    ru("metric-unknown", "{radius: {distance: 2.0, dims: 2}}", "{nearby: 2}")
    ru("radius-negative", "distance: 2.0", "distance: -2")
    ru("radius-string", "distance: 2.0", "distance: far")
    ru("radius-nan", "distance: 2.0", "distance: .nan")
    ru("radius-huge", "distance: 2.0", "distance: 1e308")
    ru("dims-four", "dims: 2", "dims: 4")
    ru("ttl-inf", "{radius: {distance: 2.0, dims: 2}}", "{ttl: .inf}")
    ru("metric-deep", "{radius: {distance: 2.0, dims: 2}}",
       "{all: [" * 25 + "everywhere" + "]}" * 25)
    ru("metric-type-unknown", "    item:", "    gizmo:")
    ru("condition-syntax", '"me.holding == none"', '"me.holding == = none"')
    ru("condition-deep-parens", '"me.holding == none"',
       '"' + "(" * 3000 + "true" + ")" * 3000 + '"')
    ru("condition-long-chain", '"me.holding == none"', '"' + " and ".join(["true"] * 3000) + '"')
    ru("condition-deep-not", '"me.holding == none"', '"' + "not " * 3000 + 'true"')
    ru("condition-unicode", '"me.holding == none"', '"me.holdin\u0261 == none"')
    ru("condition-number-1e3", '"me.holding == none"', '"1e3 > 2.5E1"')
    ru("condition-empty", '"me.holding == none"', '""')
    ru("selector-initial-unknown", "initial: searching", "initial: nowhere")
    ru("selector-no-states", "  states:\n", "  states: {}\n  unused:\n")
    ru("selector-many-states", "      final: true\n", "      transitions: [{when: idle, to: s0}]\n"
       + "".join(
        f"    s{k}:\n      rules: [{{run: Wander}}]\n      transitions: [{{when: idle, to: "
        f"s{k + 1}}}]\n" for k in range(300))
       + "    s300:\n      rules: [{run: Wander}]\n      final: true\n")
    ru("selector-run-unknown", "{run: Wander}\n      final", "{run: Wonder}\n      final")
    ru("imports-self", "imports: [_min-behaviours.yaml]", "imports: [ru-imports-self.yaml]")
    ru("imports-missing", "imports: [_min-behaviours.yaml]", "imports: [nowhere.yaml]")
    ru("imports-directory", "imports: [_min-behaviours.yaml]", "imports: [.]")
    ru("imports-binary", "imports: [_min-behaviours.yaml]", "imports: [raw-binary-junk.yaml]")
    ru("imports-scenario", "imports: [_min-behaviours.yaml]", "imports: [sc-valid.yaml]")
    ru("imports-twice", "imports: [_min-behaviours.yaml]",
       "imports: [_min-behaviours.yaml, _min-behaviours.yaml]")
    ru("imports-string", "imports: [_min-behaviours.yaml]", "imports: _min-behaviours.yaml")
    ru("imports-cycle-a", "imports: [_min-behaviours.yaml]",
       "imports: [_min-behaviours.yaml, ru-imports-cycle-b.yaml]")
    ru("imports-cycle-b", "imports: [_min-behaviours.yaml]",
       "imports: [_min-behaviours.yaml, ru-imports-cycle-a.yaml]")
    ru("messages-weird", "conditions:",
       "messages:\n  help_call: {fields: {x: complex}}\nconditions:")
    ru("types-huge-attribute", "conditions:", "types:\n  item: {attributes: {w: {kind: float, "
       "default: 1e400}}}\nconditions:")


def behaviour_cases() -> None:
    """Behaviour files: actions, parameters, trees."""
    be("valid", "kind: behaviours", "kind: behaviours")
    be("action-unknown", "action: wander", "action: teleport")
    be("speed-inf", "speed: 0.3", "speed: .inf")
    be("speed-nan", "speed: 0.3", "speed: .nan")
    be("speed-string", "speed: 0.3", "speed: fast")
    be("speed-huge", "speed: 0.3", "speed: 1e300")
    be("param-unknown", "turn_every: 6.0", "turn_every: 6.0, warp: 9")
    be("hlb-deep", "llb:", "hlb:\n  Deep:\n    tree:\n" + "".join(
        "      " + "  " * i + "- sequence:\n" for i in range(30)) + "      " + "  " * 30
       + "- Wander\nllb:")
    be("hlb-recursive", "llb:",
       "hlb:\n  A: {tree: {sequence: [B]}}\n  B: {tree: {sequence: [A]}}\nllb:")
    be("decorator-unknown", "llb:", "hlb:\n  A: {tree: {forever_and_ever: Wander}}\nllb:")
    be("llb-empty", "  Wander:\n    doc: move at random\n    action: wander\n"
       "    with: {speed: 0.3, turn_every: 6.0}\n", "  Wander: {}\n")
    be("llb-list", "llb:\n", "llb: []\nunused:\n")


def main() -> int:
    issue_cases()
    text_cases()
    header_cases()
    scenario_cases()
    rules_cases()
    behaviour_cases()
    OUT.mkdir(parents=True, exist_ok=True)
    support = {"_min-rules.yaml": RULES, "_min-behaviours.yaml": BEHAVIOURS}
    for old in OUT.glob("*.yaml"):
        if old.name not in CASES and old.name not in support:
            old.unlink()
    for name, content in {**support, **CASES}.items():
        path = OUT / name
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8", newline="")
    print(f"{len(CASES)} cases in {OUT}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
