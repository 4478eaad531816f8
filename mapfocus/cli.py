"""The ``mapfocus`` command: a thin layer over the library.

Exit status: 0 success, 1 invalid input (diagnostics printed), 2 usage
error. Whatever the input, no Python traceback reaches the user.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from typing import Any

from mapfocus.diagnostics import Diagnostic
from mapfocus.errors import ConfigError, MapFocusError

EXIT_OK, EXIT_INVALID, EXIT_USAGE, EXIT_INTERNAL = 0, 1, 2, 3


def _cmd_validate(args: argparse.Namespace) -> int:
    from mapfocus.validate import UsageError, format_report, validate_paths

    try:
        report = validate_paths(args.paths)
    except UsageError as exc:
        print(f"mapfocus validate: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    if args.format == "json":
        print(json.dumps(report.to_json(), indent=2))
    else:
        print(format_report(report), file=sys.stdout if report.ok else sys.stderr)
    return EXIT_OK if report.ok else EXIT_INVALID


def _cmd_demo(args: argparse.Namespace) -> int:
    from mapfocus.demo import run_demo

    print(run_demo(rules_path=args.rules, seed=args.seed, duration=args.duration,
                   focus=args.focus, strength=args.strength))
    return EXIT_OK


def _cmd_bench_tick(args: argparse.Namespace) -> int:
    from mapfocus.bench import tick as bench_tick

    robots = (1, 10) if args.quick else (1, 100, 1000)
    result = bench_tick.run(robots=robots, repeats=3 if args.quick else 20, seed=args.seed)
    if args.json:
        print(json.dumps(result.to_json(), indent=2))
    else:
        print(bench_tick.report(result))
    return EXIT_OK


def _cmd_bench(args: argparse.Namespace) -> int:
    from mapfocus.bench import focus as bench_focus

    sizes: dict[str, int] = (
        {"m_full": 20_000, "m_small": 2_000, "m_large": 50_000, "repeats": 5} if args.quick else {}
    )
    result = bench_focus.run(seed=args.seed, **sizes)
    if args.json:
        print(json.dumps(result.to_json(), indent=2))
    else:
        print(bench_focus.report(result))
    return EXIT_OK


def _cmd_metrics(args: argparse.Namespace) -> int:
    from mapfocus.metrics import DEFAULT_REGISTRY

    reg = DEFAULT_REGISTRY
    rows: list[dict[str, Any]] = []
    for name in reg.names():
        spec = reg.spec(name) or {}
        params = {k: {"kind": p.kind, "required": p.required,
                      **({} if p.required else {"default": _jsonable(p.default)}),
                      "min": p.min, "max": p.max, "doc": p.doc} for k, p in spec.items()}
        rows.append({"name": name, "doc": reg.docs.get(name, ""), "params": params})
    if args.json:
        print(json.dumps(rows, indent=2))
        return EXIT_OK
    for row in rows:
        print(f"{row['name']}: {row['doc'].splitlines()[0] if row['doc'] else ''}")
        for pname, p in row["params"].items():
            default = "required" if p["required"] else f"default {p['default']!r}"
            print(f"    {pname}: {p['kind']} ({default}){' - ' + p['doc'] if p['doc'] else ''}")
    return EXIT_OK


def _jsonable(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def _cmd_schema(args: argparse.Namespace) -> int:
    from mapfocus.jsonschemas import SCHEMAS

    print(json.dumps(SCHEMAS[args.kind], indent=2))
    return EXIT_OK


def _cmd_graph(args: argparse.Namespace) -> int:
    from mapfocus import draw, graphs
    from mapfocus.rules import load_rules

    rules = load_rules(args.file)
    if args.tree is not None:
        from mapfocus.compiler import robot_spec

        if rules.selector is None:
            print(f"mapfocus graph: error: {args.file} has no selector to compile",
                  file=sys.stderr)
            return EXIT_USAGE
        graph, kind = graphs.tree_graph(robot_spec(rules, args.tree)), "tree"
    elif rules.selector is not None and args.what != "behaviours":
        graph, kind = graphs.fsa_graph(rules.selector), "fsa"
    else:
        graph, kind = graphs.behaviour_graph(rules.behaviours), "behaviours"
    draw.render(graph, args.output, kind=kind, title=args.title)  # type: ignore[arg-type]
    print(f"wrote {args.output} ({kind}: {graph.number_of_nodes()} nodes, "
          f"{graph.number_of_edges()} edges)")
    return EXIT_OK


def _cmd_primitives(args: argparse.Namespace) -> int:
    from mapfocus.primitives import DEFAULT_ACTIONS

    reg = DEFAULT_ACTIONS
    rows: list[dict[str, Any]] = [{"name": n, "kind": "action", "doc": reg.doc(n),
             "params": {k: _param_json(p) for k, p in (reg.spec(n) or {}).items()}}
            for n in reg.names()]
    rows += _condition_functions()
    if args.json:
        print(json.dumps(rows, indent=2))
        return EXIT_OK
    for kind in ("action", "function"):
        print(f"{kind}s:")
        for row in (r for r in rows if r["kind"] == kind):
            first = row["doc"].splitlines()[0] if row["doc"] else ""
            print(f"  {row['name']}: {first}")
            for pname, p in row["params"].items():
                default = "required" if p["required"] else f"default {p['default']!r}"
                print(f"      {pname}: {p['kind']} ({default})")
    print("locality metrics: see 'mapfocus metrics'")
    return EXIT_OK


def _condition_functions() -> list[dict[str, Any]]:
    from mapfocus.conditions import DEFAULT_FUNCTIONS

    rows = []
    for name in DEFAULT_FUNCTIONS.names():
        fn = DEFAULT_FUNCTIONS.get(name)
        rows.append({"name": name, "kind": "function", "doc": getattr(fn, "doc", ""),
                     "params": {f"arg{i}": {"kind": k, "required": True}
                                for i, k in enumerate(getattr(fn, "params", ()))}})
    return rows


def _cmd_run(args: argparse.Namespace) -> int:
    from mapfocus.run import format_summary, run_scenario
    from mapfocus.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    try:
        scenario = scenario.with_overrides(
            robots=args.robots, items=args.items, seed=args.seed,
            focus=None if args.focus is None else args.focus == "on", strength=args.strength,
            compute_rate=args.compute_rate,
            focus_exempt=None if args.focus_exempt is None else
            [t for t in args.focus_exempt.split(",") if t])
    except ValueError as exc:
        print(f"mapfocus run: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    if args.animate and not args.out:
        print("mapfocus run: error: --animate needs --out DIR", file=sys.stderr)
        return EXIT_USAGE
    limit = scenario.time_limit if args.time_limit is None else args.time_limit
    with _Progress(limit, quiet=args.quiet) as progress:
        result = run_scenario(scenario, out_dir=args.out, time_limit=args.time_limit,
                              progress=progress)
    if args.out:
        from mapfocus.pictures import write_pictures

        result.files += [str(p) for p in write_pictures(args.out, animation=args.animate)]
    if args.json:
        print(json.dumps(result.summary(), sort_keys=True))
    else:
        print(format_summary(result))
    return EXIT_OK


class _Progress:
    """A tqdm bar over simulated seconds on stderr (off when not a terminal)."""

    def __init__(self, total: float, *, quiet: bool) -> None:
        self.total, self.quiet = total, quiet
        self.bar: Any = None

    def __enter__(self) -> Callable[[float, int], None]:
        from tqdm import tqdm

        self.bar = tqdm(total=round(self.total), unit="sim s", disable=None if not self.quiet
                        else True, file=sys.stderr, dynamic_ncols=True)

        def update(t: float, delivered: int) -> None:
            self.bar.update(round(t) - self.bar.n)
            self.bar.set_postfix(delivered=delivered, refresh=False)
        return update

    def __exit__(self, *exc: object) -> None:
        self.bar.close()


def _param_json(p: Any) -> dict[str, Any]:
    out: dict[str, Any] = {"kind": p.kind, "required": p.required, "doc": p.doc}
    if not p.required:
        out["default"] = _jsonable(p.default)
    return out


def build_parser() -> argparse.ArgumentParser:
    from mapfocus import __version__

    parser = argparse.ArgumentParser(
        prog="mapfocus",
        description="Map Focus for multi-robot systems: validate rules, run demos, benchmark.",
    )
    parser.add_argument("--version", action="version", version=f"mapfocus {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("validate", help="check rule files and folders; all errors at once")
    p.add_argument("paths", nargs="+", metavar="PATH")
    p.add_argument("--format", choices=("text", "json"), default="text")
    p.set_defaults(func=_cmd_validate)

    p = sub.add_parser("demo", help="sensors -> World Modeler -> Map Focuser, in simulated time")
    p.add_argument("--rules", default=None, help="rule file with a focus: section")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--duration", type=float, default=20.0, help="simulated seconds")
    p.add_argument("--focus", choices=("on", "off"), default="on")
    p.add_argument("--strength", type=_unit_float, default=None)
    p.set_defaults(func=_cmd_demo)

    p = sub.add_parser("bench", help="benchmarks, side by side with their baselines")
    bsub = p.add_subparsers(dest="bench", required=True, metavar="BENCH")
    b = bsub.add_parser("focus", help="Map Focuser: full pass, refocus, memory")
    b.add_argument("--quick", action="store_true", help="small sizes (a smoke run)")
    b.add_argument("--json", action="store_true")
    b.add_argument("--seed", type=int, default=7)
    b.set_defaults(func=_cmd_bench)
    b = bsub.add_parser("tick", help="per-robot tick: lean compiled trees vs stock py_trees")
    b.add_argument("--quick", action="store_true", help="1 and 10 robots, few repeats")
    b.add_argument("--json", action="store_true")
    b.add_argument("--seed", type=int, default=7)
    b.set_defaults(func=_cmd_bench_tick)

    p = sub.add_parser("run", help="run a scenario on the pymunk simulator")
    p.add_argument("scenario", metavar="SCENARIO", help="a scenario file (kind: scenario)")
    p.add_argument("--robots", type=int, default=None, help="team size (overrides the file)")
    p.add_argument("--items", type=int, default=None, help="number of items (pucks)")
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--focus", choices=("on", "off"), default=None)
    p.add_argument("--strength", type=_unit_float, default=None, help="focus strength in [0, 1]")
    p.add_argument("--time-limit", type=float, default=None, help="simulated seconds")
    p.add_argument("--compute-rate", type=float, default=None,
                   help="Selector work units per simulated second (default: free decisions)")
    p.add_argument("--focus-exempt", metavar="TYPES", default=None,
                   help="comma-separated object types focus never filters (ablation)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="write trace.jsonl, focus.json and pictures here")
    p.add_argument("--animate", choices=("gif", "mp4"), default=None,
                   help="also write an animation (needs --out)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("metrics", help="list the registered locality metrics")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_metrics)

    p = sub.add_parser("schema", help="print the JSON Schema of a file kind")
    p.add_argument("kind", nargs="?", choices=("rules", "behaviours", "scenario"),
                   default="rules")
    p.set_defaults(func=_cmd_schema)

    p = sub.add_parser("graph", help="draw behaviours, the Selector's FSA, or a compiled tree")
    p.add_argument("file", metavar="FILE", help="a behaviour or rule file")
    p.add_argument("-o", "--output", required=True,
                   help="OUT.svg, .png, .dot, .graphml or .json")
    p.add_argument("--what", choices=("behaviours", "fsa"), default=None,
                   help="for a rule file with a selector: draw its behaviours instead of its FSA")
    p.add_argument("--tree", metavar="ROBOT_TYPE", default=None,
                   help="draw the compiled py_trees tree of a robot of this type")
    p.add_argument("--title", default=None)
    p.set_defaults(func=_cmd_graph)

    p = sub.add_parser("primitives", help="list the registered actions and condition functions")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_primitives)
    return parser


def _unit_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"must be in [0, 1]: {value}")
    return value


def _print_diagnostics(items: Sequence[Diagnostic]) -> None:
    for d in items:
        print(d.format(), file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    func: Callable[[argparse.Namespace], int] = args.func
    try:
        return func(args)
    except ConfigError as exc:
        _print_diagnostics(exc.diagnostics)
        return EXIT_INVALID
    except MapFocusError as exc:
        print(f"mapfocus: error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    except KeyboardInterrupt:
        print("mapfocus: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return EXIT_OK
    except Exception as exc:  # the promise: never a traceback
        print(f"mapfocus: internal error: {type(exc).__name__}: {exc} (please report this)",
              file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
