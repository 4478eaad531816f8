"""The ``mapfocus`` command: a thin layer over the library.

Exit status: 0 success, 1 invalid input (diagnostics printed), 2 usage
error. Whatever the input, no Python traceback reaches the user.

Every flag checks its value when the command line is parsed, so a mistake
is one line naming the flag, exit 2, before any time is spent: numbers
(seeds >= 0, counts and lists within bounds, rates and durations finite and
> 0) and output paths (:mod:`mapfocus.outputs`: a file where a folder is
wanted, a read-only place, ...). ``tests/test_hostile_cli.py`` holds the
table of bad invocations this promise is tested on.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Callable, Sequence
from typing import Any, NoReturn

from mapfocus.diagnostics import Diagnostic
from mapfocus.errors import ConfigError, MapFocusError
from mapfocus.lang.kinds import FILE_KINDS

__all__ = ["EXIT_INTERNAL", "EXIT_INVALID", "EXIT_OK", "EXIT_USAGE", "MAX_COUNT", "MAX_LIST",
           "build_parser", "main"]

EXIT_OK, EXIT_INVALID, EXIT_USAGE, EXIT_INTERNAL = 0, 1, 2, 3


def _cmd_validate(args: argparse.Namespace) -> int:
    from mapfocus.lang.validate import UsageError, format_report, validate_paths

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
    from mapfocus.sim.demo import run_demo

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


def _cmd_bench_sweep(args: argparse.Namespace) -> int:
    from mapfocus.bench import sweep as bench_sweep

    result = bench_sweep.run(workers=args.workers,
                             seeds=(1, 2) if args.quick else bench_sweep.SEEDS,
                             time_limit=30.0 if args.quick else bench_sweep.TIME_LIMIT)
    print(json.dumps(result.to_json(), indent=2) if args.json else bench_sweep.report(result))
    return EXIT_OK


def _cmd_bench_sim(args: argparse.Namespace) -> int:
    from mapfocus.bench import sim as bench_sim

    robots = args.robots or ((4, 10) if args.quick else bench_sim.ROBOTS)
    durations = dict.fromkeys(robots, 3.0) if args.quick else None
    result = bench_sim.run(robots=robots, durations=durations, seed=args.seed,
                           floor_steps=20 if args.quick else 100,
                           reference=not args.no_reference)
    print(json.dumps(result.to_json(), indent=2) if args.json else bench_sim.report(result))
    return EXIT_OK


def _robot_counts(text: str) -> tuple[int, ...]:
    """``--robots 4,10``: positive team sizes, comma-separated."""
    try:
        counts = tuple(int(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected team sizes like 4,10, not {text!r}") from None
    if not counts or min(counts) < 1:
        raise argparse.ArgumentTypeError(f"team sizes must be >= 1, not {text!r}")
    if max(counts) > MAX_COUNT:
        raise argparse.ArgumentTypeError(f"team sizes must be <= {MAX_COUNT}, not {text!r}")
    return counts


MAX_COUNT = 100_000
"""The most robots (or items) a command-line flag may ask for. Only a bound
against typing mistakes: the shipped 1000-robot scenario is 100 times smaller,
and a team of 10**8 spent minutes being built before its layout was refused."""

MAX_LIST = 10_000
"""The most values a list flag (``--seeds 1-N``, ``--team-sizes``) may expand
to: a sweep of more runs than this is a typing mistake, and ``--seeds
99999999999`` used to end in a ``MemoryError``."""


def _int_arg(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None


def _seed(text: str) -> int:
    """``--seed``: an integer >= 0 (numpy's generators refuse negative seeds).

    >>> _seed("7"), _seed(" 0 ")
    (7, 0)
    >>> _seed("-1")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: a seed is an integer >= 0, not -1
    """
    value = _int_arg(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"a seed is an integer >= 0, not {value}")
    return value


def _team_size(text: str) -> int:
    """``run --robots``: 1 to :data:`MAX_COUNT` robots."""
    value = _int_arg(text)
    if not 1 <= value <= MAX_COUNT:
        raise argparse.ArgumentTypeError(f"must be in [1, {MAX_COUNT}]: {value}")
    return value


def _item_count(text: str) -> int:
    """``run --items``: 0 (a run with nothing to carry) to :data:`MAX_COUNT` items."""
    value = _int_arg(text)
    if not 0 <= value <= MAX_COUNT:
        raise argparse.ArgumentTypeError(f"must be in [0, {MAX_COUNT}]: {value}")
    return value


def _finite_positive(text: str, *, unit: str = "") -> float:
    """A rate or a duration: a finite number > 0 (``nan``, ``inf``, ``1e999``,
    0 and negatives refused); ``unit`` (" of seconds") goes into the messages.

    >>> _finite_positive("2.5e1")
    25.0
    >>> _finite_positive("1e999")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: must be a finite number > 0, not 1e999
    """
    import math

    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number{unit}: {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number{unit} > 0, not {text}")
    return value


def _list_size(text: str, *, n_means_1_to_n: bool) -> int:
    """How many values ``--seeds``/``--team-sizes`` text stands for, counted
    without building them (0 when it does not parse: the parser then says
    why). With ``n_means_1_to_n`` (``--seeds N``) a lone number ``N`` is ``N``.

    >>> _list_size("2-5,8", n_means_1_to_n=False), _list_size("30", n_means_1_to_n=True)
    (5, 30)
    """
    if n_means_1_to_n and text.strip().isdigit():
        return int(text)
    total = 0
    for part in text.split(","):
        lo, sep, hi = part.strip().partition("-")
        try:
            total += int(hi) - int(lo) + 1 if sep else 1
        except ValueError:
            return 0
    return total


def _workers(text: str) -> int:
    """``--workers``: 1 to 4 per core (at least 32). More only slows a sweep
    down, and ``--dask local --workers 100000`` started that many processes."""
    value = _positive_int(text)
    most = max(32, 4 * (os.cpu_count() or 1))
    if value > most:
        raise argparse.ArgumentTypeError(
            f"at most {most} on this machine ({os.cpu_count() or 1} cores): {value}")
    return value


def _bounded_list(text: str, *, n_means_1_to_n: bool = False) -> None:
    if _list_size(text, n_means_1_to_n=n_means_1_to_n) > MAX_LIST:
        raise argparse.ArgumentTypeError(
            f"{text!r} stands for more than {MAX_LIST} values (a typing mistake?)")


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from mapfocus.experiments.reproduce import reproduce

    done = reproduce(args.scenario, args.output, quick=args.quick, team_sizes=args.team_sizes,
                     seeds=args.seeds, time_limit=args.time_limit, workers=args.workers,
                     progress=not args.quiet)
    print(f"{done.db}: {done.sweep}")
    print(f"report:  {done.report}")
    for path in done.figures:
        print(f"figure:  {path}")
    return EXIT_INVALID if done.sweep is not None and done.sweep.failures else EXIT_OK


def _cmd_bench(args: argparse.Namespace) -> int:
    from mapfocus.bench import focus as bench_focus

    # --quick keeps every map size of the small-map workload, with a few passes.
    sizes: dict[str, Any] = (
        {"m_full": 20_000, "m_small": 2_000, "m_large": 50_000, "repeats": 5,
         "small_passes": 3} if args.quick else {}
    )
    result = bench_focus.run(seed=args.seed, **sizes)
    if args.json:
        print(json.dumps(result.to_json(), indent=2))
    else:
        print(bench_focus.report(result))
    return EXIT_OK


def _cmd_metrics(args: argparse.Namespace) -> int:
    from mapfocus.focus.metrics import DEFAULT_REGISTRY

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
    width = _text_width()
    for row in rows:
        print(_wrapped(f"{row['name']}: ", row["doc"], "", "    ", width))
        for pname, p in row["params"].items():
            default = "required" if p["required"] else f"default {p['default']!r}"
            print(_wrapped(f"{pname}: {p['kind']} ({default}){' - ' if p['doc'] else ''}",
                           p["doc"] or "", "    ", "        ", width))
    return EXIT_OK


def _graph_error(path: str, code: str, message: str, hint: str | None,
                 mark: Any = None) -> NoReturn:
    """Raise a located ``mapfocus graph`` error (printed as a diagnostic, exit 1)."""
    from mapfocus.diagnostics import Diagnostics, Mark

    sink = Diagnostics()
    sink.error(mark if mark is not None else Mark(path), code, message, hint=hint)
    raise ConfigError(sink.sorted())


def _graph_source(args: argparse.Namespace) -> tuple[str, str]:
    """The rule or behaviour file ``graph`` draws and the label of its tree's root.

    A scenario has no graph of its own: with ``--tree NAME`` (one of its robot
    types or robot ids, checked) it stands for the rule file that robot runs;
    without, the error says what to draw instead. Any other file is drawn
    itself, ``--tree``'s name (default ``robot``) labelling the root.
    """
    from mapfocus.diagnostics import Diagnostics, did_you_mean
    from mapfocus.lang.yamlsource import MapNode, load_yaml

    root = load_yaml(args.file, diagnostics=Diagnostics(), keep_whole=True)
    kind_node = root.get("kind") if isinstance(root, MapNode) else None
    if getattr(kind_node, "value", None) != "scenario":
        return args.file, args.tree or "robot"
    from mapfocus.lang.scenario import load_scenario

    scenario = load_scenario(args.file)
    rules_file = os.path.relpath(scenario.rules)
    rules_file = scenario.rules if rules_file.startswith("..") else rules_file
    types = sorted(scenario.robot_types)
    if args.tree is None:
        _graph_error(args.file, "graph-scenario",
                     "a scenario has no graph of its own (it places robots running rule "
                     "files)",
                     f"graph its rule file ({rules_file}) for its behaviours and Selector, or "
                     f"add --tree ROBOT_TYPE for one robot's compiled tree (robot types: "
                     f"{', '.join(types)})", getattr(kind_node, "mark", None))
    robots = {r.id: r.type for r in scenario.robots()}
    robot_type = robots.get(args.tree, args.tree)
    if robot_type not in scenario.robot_types:
        types_node = root.key_node("robot_types") if isinstance(root, MapNode) else None
        _graph_error(args.file, "unknown-robot",
                     f"--tree {args.tree}: the scenario has no robot type or robot id "
                     f"'{args.tree}'",
                     did_you_mean(args.tree, [*types, *robots]) or
                     f"robot types: {', '.join(types)}; robot ids: {', '.join(sorted(robots))}",
                     getattr(types_node, "mark", None))
    return scenario.rules_for(robot_type), args.tree


def _jsonable(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def _cmd_schema(args: argparse.Namespace) -> int:
    from mapfocus.lang.jsonschemas import SCHEMAS

    text = json.dumps(SCHEMAS[args.kind], indent=2) + "\n"
    if args.out is None:
        sys.stdout.write(text)
        return EXIT_OK
    # A schema file of one's own, for the `# yaml-language-server: $schema=...`
    # comment of files that live away from this package's schemas/ folder.
    try:
        folder = os.path.dirname(args.out)
        if folder:
            os.makedirs(folder, exist_ok=True)
        with open(args.out, "w", encoding="utf-8") as f:
            f.write(text)
    except OSError as exc:
        print(f"mapfocus schema: error: cannot write {args.out}: {exc.strerror or exc}",
              file=sys.stderr)
        return EXIT_USAGE
    print(f"wrote {args.out} (the JSON Schema of {args.kind} files)")
    return EXIT_OK


def _cmd_graph(args: argparse.Namespace) -> int:
    from mapfocus.lang.rules import load_rules
    from mapfocus.viz import graphs

    rules_file, label = _graph_source(args)
    rules = load_rules(rules_file)
    if args.protocol is not None:
        graph, kind = _protocol_graph(args, rules), "fsa"
    elif args.tree is not None:
        from mapfocus.robot.compiler import robot_spec

        if rules.selector is None:
            print(f"mapfocus graph: error: {rules_file} has no selector to compile",
                  file=sys.stderr)
            return EXIT_USAGE
        graph, kind = graphs.tree_graph(robot_spec(rules, label)), "tree"
    elif rules.selector is not None and args.what != "behaviours":
        graph, kind = graphs.fsa_graph(rules.selector), "fsa"
    else:
        if not rules.behaviours.defs:
            # A focus-only (or types-only) rule file: a graph of it would be
            # empty, which says nothing; say what can be drawn instead.
            _graph_error(args.file, "nothing-to-draw",
                         f"{args.file} declares no behaviour and no selector: there is "
                         "nothing to draw",
                         f"draw one of its protocols with --protocol "
                         f"{next(iter(rules.behaviours.protocols))}"
                         if rules.behaviours.protocols else
                         "graph a behaviour file, or a rule file with a 'selector:' "
                         "(its FSA, or --tree for its compiled tree)")
        graph, kind = graphs.behaviour_graph(rules.behaviours), "behaviours"
    from mapfocus.outputs import make_parent

    suffix = os.path.splitext(args.output)[1].lower()
    if suffix in graphs.DATA_WRITERS:  # graphs as data need no matplotlib (the core install)
        graphs.DATA_WRITERS[suffix](graph, make_parent(args.output))
    else:
        from mapfocus.viz import graphdraw as draw

        if suffix in draw.SUFFIXES:  # an unknown one is refused by render, no folder made
            make_parent(args.output)
        draw.render(graph, args.output, kind=kind, title=args.title)  # type: ignore[arg-type]
    print(f"wrote {args.output} ({kind}: {graph.number_of_nodes()} nodes, "
          f"{graph.number_of_edges()} edges)")
    return EXIT_OK


def _cmd_export_xml(args: argparse.Namespace) -> int:
    """``mapfocus export-xml``: BehaviorTree.CPP format-4 XML of a robot's tree
    (a rule file with a selector, or a scenario's robot) or of a behaviour
    file's HLB and CB roles."""
    from mapfocus.bt import btcpp
    from mapfocus.lang.rules import load_rules

    rules_file, robot = _xml_source(args)
    rules = load_rules(rules_file)
    if args.behaviour is None and (robot is not None or rules.selector is not None):
        from mapfocus.robot.compiler import robot_spec

        if rules.selector is None:
            _graph_error(rules_file, "no-selector", f"--robot {robot}: {rules_file} has no "
                         "selector, so no robot tree", "export its behaviours: drop --robot")
        label = robot or "robot"
        trees = [(label, robot_spec(rules, label))]
    else:
        trees = btcpp.behaviour_trees(rules.behaviours, args.behaviour, path=rules_file)
    text = btcpp.export_xml(trees) + "\n"
    if args.output is None:
        sys.stdout.write(text)
        return EXIT_OK
    from mapfocus.outputs import make_parent

    with open(make_parent(args.output), "w", encoding="utf-8") as f:
        f.write(text)
    print(f"wrote {args.output} ({len(trees)} tree{'s' if len(trees) != 1 else ''}, "
          f"main {trees[0][0]!r})")
    return EXIT_OK


def _xml_source(args: argparse.Namespace) -> tuple[str, str | None]:
    """The rule or behaviour file ``export-xml`` reads and the robot named (a
    scenario stands for the rule file of ``--robot``, a robot type or id)."""
    from mapfocus.diagnostics import Diagnostics, did_you_mean
    from mapfocus.lang.yamlsource import MapNode, load_yaml

    if args.robot is not None and args.behaviour is not None:
        _graph_error(args.file, "export-choice", "give --robot or --behaviour, not both", None)
    root = load_yaml(args.file, diagnostics=Diagnostics(), keep_whole=True)
    kind_node = root.get("kind") if isinstance(root, MapNode) else None
    if getattr(kind_node, "value", None) != "scenario":
        return args.file, args.robot
    from mapfocus.lang.scenario import load_scenario

    scenario = load_scenario(args.file)
    types = sorted(scenario.robot_types)
    robots = {r.id: r.type for r in scenario.robots()}
    if args.robot is None:
        _graph_error(args.file, "export-scenario", "a scenario places robots running rule "
                     "files: name one with --robot",
                     f"robot types: {', '.join(types)}; robot ids: {', '.join(sorted(robots))}",
                     getattr(kind_node, "mark", None))
    robot_type = robots.get(args.robot, args.robot)
    if robot_type not in scenario.robot_types:
        _graph_error(args.file, "unknown-robot", f"--robot {args.robot}: the scenario has no "
                     f"robot type or robot id '{args.robot}'",
                     did_you_mean(args.robot, [*types, *robots]) or
                     f"robot types: {', '.join(types)}; robot ids: {', '.join(sorted(robots))}",
                     None)
    if args.behaviour is not None:
        return scenario.rules_for(robot_type), None
    return scenario.rules_for(robot_type), args.robot


#: The largest XML file ``import-xml`` reads.
_MAX_XML_BYTES = 4 << 20


def _cmd_import_xml(args: argparse.Namespace) -> int:
    """``mapfocus import-xml``: a BehaviorTree.CPP format-4 tree as a behaviour file."""
    from mapfocus.bt import btcpp
    from mapfocus.diagnostics import Mark

    try:
        with open(args.file, "rb") as f:
            data = f.read(_MAX_XML_BYTES + 1)
    except OSError as exc:
        print(f"mapfocus import-xml: error: cannot read {args.file}: {exc.strerror or exc}",
              file=sys.stderr)
        return EXIT_INVALID
    if len(data) > _MAX_XML_BYTES:
        _graph_error(args.file, "btcpp-too-big", f"larger than {_MAX_XML_BYTES >> 20} MiB",
                     None, Mark(args.file))
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        _graph_error(args.file, "btcpp-xml", "not UTF-8 text", None, Mark(args.file, line))
    out = btcpp.import_xml(text, args.file, imports=args.imports)
    if args.output is None:
        sys.stdout.write(out)
        return EXIT_OK
    from mapfocus.outputs import make_parent

    with open(make_parent(args.output), "w", encoding="utf-8") as f:
        f.write(out)
    print(f"wrote {args.output} (check it with: mapfocus validate {args.output})")
    return EXIT_OK


def _protocol_graph(args: argparse.Namespace, rules: Any) -> Any:
    """The automaton of ``--protocol NAME[:ROLE]`` (the first role by default)."""
    from mapfocus.diagnostics import did_you_mean
    from mapfocus.viz import graphs

    name, _, role = str(args.protocol).partition(":")
    protocols = rules.behaviours.protocols
    proto = protocols.get(name)
    if proto is None:
        _graph_error(args.file, "unknown-protocol", f"{args.file} declares no protocol '{name}'",
                     did_you_mean(name, protocols) or (
                         "its protocols: " + ", ".join(protocols) if protocols
                         else "it declares none (and imports none)"))
    role = role or next(iter(proto.roles))
    if role not in proto.roles:
        _graph_error(args.file, "unknown-role", f"protocol '{name}' has no role '{role}'",
                     did_you_mean(role, proto.roles) or "its roles: " + ", ".join(proto.roles))
    return graphs.protocol_graph(proto, role)


def _cmd_primitives(args: argparse.Namespace) -> int:
    from mapfocus.lang.plugins import Plugins
    from mapfocus.lang.reference import (
        DEFAULT_MESSAGES,
        format_markdown,
        format_text,
        load_messages,
        reference_rows,
    )

    # The default bundle: what `validate` checks against, installed plugins included.
    plugins = Plugins.builtin() if args.builtin else Plugins.default()
    rows = reference_rows(plugins, load_messages(args.rules, plugins))
    # Where the messages come from, as a reader can find it (not this machine's path).
    source = ", ".join(args.rules) if args.rules else os.path.join(
        "mapfocus", "data", os.path.basename(DEFAULT_MESSAGES))
    if args.json:
        print(json.dumps(rows, indent=2))
    elif args.markdown:
        sys.stdout.write(format_markdown(rows, source=source))
    else:
        print(format_text(rows, width=_text_width(), source=source))
    return EXIT_OK


def _text_width() -> int:
    """The width descriptions are wrapped to: the terminal's, kept readable."""
    import shutil

    return max(60, min(shutil.get_terminal_size((100, 24)).columns, 100))


def _wrapped(head: str, doc: str, indent: str, hang: str, width: int) -> str:
    """``head`` then the whole of ``doc``, wrapped (:func:`mapfocus.lang.reference.wrapped`)."""
    from mapfocus.lang.reference import wrapped

    return wrapped(head, doc, indent, hang, width)


def _cmd_run(args: argparse.Namespace) -> int:
    from mapfocus.lang.scenario import load_scenario
    from mapfocus.sim.run import format_summary, run_scenario
    from mapfocus.sim.world import LayoutError

    scenario = load_scenario(args.scenario)
    try:
        scenario = scenario.with_overrides(
            robots=args.robots, items=args.items, seed=args.seed,
            focus=None if args.focus is None else args.focus == "on", strength=args.strength,
            compute_rate=args.compute_rate,
            focus_exempt=_focus_exempt(args.focus_exempt, scenario))
    except ValueError as exc:
        print(f"mapfocus run: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    if args.animate and not args.out:
        print("mapfocus run: error: --animate needs --out DIR", file=sys.stderr)
        return EXIT_USAGE
    blocked = _run_outputs_blocked(args.out, args.animate)
    if blocked:  # before the run, not after its minutes
        print(f"mapfocus run: error: argument --out: {blocked}", file=sys.stderr)
        return EXIT_USAGE
    needed = scenario.task.supporters + 1
    if args.robots is not None and args.robots < needed and scenario.items.count > 0:
        # validate warns of it in the file (team-too-small); --robots says it here
        print(f"mapfocus run: warning: a team of {args.robots} robot"
              f"{'s' if args.robots != 1 else ''} can never carry an item: the carry rule "
              f"needs {needed} (the holder and task.supporters = {scenario.task.supporters})",
              file=sys.stderr)
    limit = scenario.time_limit if args.time_limit is None else args.time_limit
    if limit < scenario.dt:  # not one step: nothing would be simulated
        print(f"mapfocus run: error: argument --time-limit: {limit:g} s is shorter than one "
              f"time step of the scenario (dt = {scenario.dt:g} s)", file=sys.stderr)
        return EXIT_USAGE
    observers = _run_observers(args, scenario)
    if isinstance(observers, str):
        print(f"mapfocus run: error: {observers}", file=sys.stderr)
        return EXIT_USAGE
    if args.out:  # every --out run keeps its state log (mapfocus.sim.statelog)
        from mapfocus.sim.statelog import StateLogger

        observers.append(StateLogger(args.out))
    if args.mcap:  # an MCAP file for Foxglove (mapfocus.sim.mcaplog; needs the mcap extra)
        from mapfocus.outputs import make_parent
        from mapfocus.sim.mcaplog import McapRecorder

        observers.append(McapRecorder(make_parent(args.mcap)))
    live = _live_page(args, observers)  # its port is taken (or refused) before the run
    try:
        with _Progress(limit, quiet=args.quiet) as progress:
            result = run_scenario(scenario, out_dir=args.out, time_limit=args.time_limit,
                                  progress=progress, engine=args.engine, observers=observers)
    except LayoutError as exc:
        if live is not None:
            live.close()
        if args.robots is None and args.items is None:
            raise  # the file's own counts do not fit: invalid input, as main() says
        # Counts asked for on the command line that do not fit: a bad option
        # value, like the overrides with_overrides refuses above.
        print(f"mapfocus run: error: {exc} (ask for fewer with --robots / --items)",
              file=sys.stderr)
        return EXIT_USAGE
    except BaseException:
        if live is not None:
            live.close()
        raise
    result.files += [f for o in observers for f in getattr(o, "files", [])]
    failed = _write_run_pictures(args.out, args.animate, result) if args.out else None
    if args.json:
        print(json.dumps(result.summary(), sort_keys=True))
    else:
        print(format_summary(result))
    if live is not None:
        _live_finished(args, live, result)
    if failed:
        print(f"mapfocus run: error: {failed}", file=sys.stderr)
        return EXIT_INVALID
    return EXIT_OK


def _live_page(args: argparse.Namespace, observers: list[Any]) -> Any:
    """``run --live``: the page's server, started (its feed added to
    ``observers``), or None without ``--live``."""
    if not args.live:
        return None
    from mapfocus.viz.replay.live import LivePage

    live = LivePage(host=args.bind or "127.0.0.1", port=8765 if args.port is None else args.port)
    observers.append(live.feed)
    _run_notice(f"live page at {live.url}")
    return live


def _live_finished(args: argparse.Namespace, live: Any, result: Any) -> None:
    """After a ``--live`` run: the page shows the finished run until Ctrl-C
    (or ends now with ``--live-exit``)."""
    try:
        live.finished(result.summary(), args.out)
        if not args.live_exit:
            _run_notice(f"the finished run stays at {live.url} (Ctrl-C to stop)")
            sys.stderr.flush()
            sys.stdout.flush()
            live.serve_until_interrupted()
    finally:
        live.close()


def _cmd_replay(args: argparse.Namespace) -> int:
    """``mapfocus replay DIR``: a run folder on a local page until Ctrl-C
    (:mod:`mapfocus.viz.replay`)."""
    from mapfocus.viz.replay.data import load_run
    from mapfocus.viz.replay.server import ReplayServer

    if not args.bind.strip():
        print("mapfocus replay: error: argument --bind: an address is needed (127.0.0.1, * "
              "or a host's address)", file=sys.stderr)
        return EXIT_USAGE
    server = ReplayServer(load_run(args.dir), host=args.bind, port=args.port)
    try:
        print(f"mapfocus replay: {args.dir} at {server.url} (Ctrl-C to stop)", flush=True)
        if args.open:
            import webbrowser

            webbrowser.open(server.url)
        if args.serve_for is None:
            server.serve_forever()
        else:  # scripts and tests: serve a while, then end
            server.start()
            import time

            time.sleep(args.serve_for)
    except KeyboardInterrupt:
        pass
    finally:
        server.close()
    return EXIT_OK


def _run_observers(args: argparse.Namespace, scenario: Any) -> list[Any] | str:
    """The watchers of a run (``--monitor``, ``--btlog``, ``--pace``:
    :mod:`mapfocus.sim.monitor`), or why the flags do not go together."""
    if args.btlog and not args.out:
        return "--btlog needs --out DIR"
    if args.bind is not None and args.monitor is None and not args.live:
        return "--bind needs --monitor or --live"
    if not args.live and (args.port is not None or args.live_exit):
        return f"{'--port' if args.port is not None else '--live-exit'} needs --live"
    if args.bind is not None and not args.bind.strip():
        return "argument --bind: an address is needed (127.0.0.1, * or a host's address)"
    if args.btlog and os.path.lexists(os.path.join(args.out, "btlog")) and \
            not os.path.isdir(os.path.join(args.out, "btlog")):
        return (f"argument --out: '{os.path.join(args.out, 'btlog')}' is a file: the run "
                f"writes its .btlog files in that folder")
    if args.monitor is None and not args.btlog and args.pace is None and not args.live:
        return []
    from mapfocus.sim.monitor import BtlogRecorder, GrootMonitor, Pacer

    observers: list[Any] = []
    if args.monitor is not None:
        robots = len(list(scenario.robots()))
        if args.monitor + 2 * robots - 1 > 65535:
            return (f"argument --monitor: {robots} robots need ports {args.monitor} to "
                    f"{args.monitor + 2 * robots - 1}, past 65535: choose a base port of at "
                    f"most {65536 - 2 * robots}")
        observers.append(GrootMonitor(args.monitor, host=args.bind or "127.0.0.1",
                                      notice=_run_notice))
    if args.btlog:
        observers.append(BtlogRecorder(args.out))
    watched = args.monitor is not None or args.live
    pace = args.pace if args.pace is not None else 1.0 if watched else None
    if pace is not None:
        observers.append(Pacer(pace))
    return observers


def _cmd_mcap(args: argparse.Namespace) -> int:
    """``mapfocus mcap DIR -o FILE``: the MCAP file of a finished run's
    ``--out`` folder, the bytes ``run --mcap`` writes (:mod:`mapfocus.sim.mcaplog`)."""
    from mapfocus.outputs import make_parent
    from mapfocus.sim.mcaplog import convert, message_counts

    path = convert(args.dir, make_parent(args.output))
    counts = message_counts(path)
    print(f"mapfocus mcap: wrote {path}: {sum(counts.values())} messages on "
          f"{len(counts)} channels")
    return EXIT_OK


def _cmd_monitor(args: argparse.Namespace) -> int:
    """``mapfocus monitor``: the terminal team view (:mod:`mapfocus.bt.teamview`)."""
    import time

    from mapfocus.bt.groot2 import MonitorError
    from mapfocus.bt.teamview import connect_team, team_snapshot, watch

    clients = connect_team(args.host, args.base, args.robots, timeout=args.timeout)
    robots = watch(clients)
    clear = "\x1b[H\x1b[2J" if sys.stdout.isatty() else ""
    try:
        while True:
            try:
                text = team_snapshot(robots)
            except MonitorError:
                if args.once:
                    raise
                print("mapfocus monitor: the run stopped answering (it has ended)",
                      file=sys.stderr)
                return EXIT_OK
            head = (f"mapfocus monitor: {len(robots)} robot{'s' if len(robots) != 1 else ''}"
                    f" on {args.host}, ports {args.base} to {args.base + 2 * len(robots) - 1}")
            print(f"{clear}{head}\n\n{text}", flush=True)
            if args.once:
                return EXIT_OK
            time.sleep(args.interval)
            if not clear:
                print()
    finally:
        for c in clients:
            c.close()


def _run_notice(text: str) -> None:
    print(f"mapfocus run: {text}", file=sys.stderr)


def _run_outputs_blocked(out: str | None, animate: str | None) -> str | None:
    """Why ``run --out DIR`` cannot write its files, or None. The folder
    itself was checked when the command line was parsed
    (:func:`mapfocus.outputs.dir_arg`); here: a folder in the way of one of
    the files, and an MP4 without ffmpeg, found before the run."""
    if out is None:
        return None
    names = ["trace.jsonl", "state.jsonl.gz", "focus.json", "arena.png", "focus.png"]
    names += [f"arena.{animate}"] if animate else []
    for name in names:
        if os.path.isdir(os.path.join(out, name)):
            return f"'{os.path.join(out, name)}' is a folder: the run writes its {name} there"
    if animate:
        from mapfocus.viz.arena import PictureError, check_animation

        try:
            check_animation(os.path.join(out, f"arena.{animate}"))
        except PictureError as exc:
            return str(exc)
    return None


def _write_run_pictures(out: str, animate: Any, result: Any) -> str | None:
    """Draw the pictures of a finished run into ``out``; what went wrong, or
    None. A failure here keeps the run: its trace and focus.json are
    written already, and the summary is still printed."""
    from mapfocus.viz.arena import write_pictures

    if not result.steps:  # done before its first step (no items): nothing to draw
        print(f"mapfocus run: no pictures: the run took no step (its trace is in {out})",
              file=sys.stderr)
        return None
    try:
        result.files += [str(p) for p in write_pictures(out, animation=animate)]
    except (MapFocusError, OSError) as exc:
        what = f"{exc.filename}: {exc.strerror}" if isinstance(exc, OSError) and \
            exc.filename else str(exc)
        return (f"cannot draw the pictures ({what}); the run's trace.jsonl and "
                f"focus.json are kept in {out}")
    return None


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


def _cmd_experiment(args: argparse.Namespace) -> int:
    from mapfocus.experiments.bundle import bundle_scenario
    from mapfocus.experiments.store import ResultStore
    from mapfocus.experiments.sweep import plan, sweep

    extra = dict(args.set or [])
    if args.time_limit is not None:
        extra["time_limit"] = args.time_limit
    bundle = bundle_scenario(args.scenario)
    try:
        tasks = plan(bundle, team_sizes=args.team_sizes, seeds=args.seeds, focus=args.focus,
                     strengths=args.strength, extra=extra, vary=dict(args.vary or []))
    except ValueError as exc:
        print(f"mapfocus experiment: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    with ResultStore(args.db) as store:
        before = len(store)
        try:
            report = sweep(tasks, store, workers=args.workers, dask=args.dask,
                           progress=not args.quiet)
        except KeyboardInterrupt:
            print(f"mapfocus experiment: interrupted; {len(store) - before} new runs are "
                  f"stored in {args.db}: run the same command again to resume",
                  file=sys.stderr)
            return 130
    print(f"{args.db}: {report}")
    print(f"  content hash {bundle.content_hash[:16]}  code hash {tasks[0].key.code_hash[:16]}")
    for params, error in report.failures[:10]:
        print(f"  failed: {params.as_dict()}: {error}", file=sys.stderr)
    if len(report.failures) > 10:
        print(f"  ... and {len(report.failures) - 10} more failures", file=sys.stderr)
    return EXIT_INVALID if report.failures else EXIT_OK


def _cmd_export(args: argparse.Namespace) -> int:
    from pathlib import Path

    from mapfocus.experiments.store import ResultStore, export

    if not Path(args.db).is_file():
        print(f"mapfocus export: error: no results store at {args.db}", file=sys.stderr)
        return EXIT_USAGE
    out = args.output if args.output is not None else str(Path(args.db).parent)
    with ResultStore(args.db, readonly=True) as store:
        # A prefix matching nothing is an error (StoreError, exit 1) raised
        # before any file is written, not an empty CSV.
        written = export(store, out, content_hash=args.content_hash)
        groups = store.groups()
    for g in groups:
        print(f"{g['scenario']}: {g['runs']} runs (content hash {g['content_hash'][:16]}, "
              f"code hash {g['code_hash'][:16]})")
    for path in written:
        print(f"wrote {path}")
    return EXIT_OK


def _store_rows(db: str, command: str, content_hash: str | None = None,
                code_hash: str | None = None) -> list[dict[str, Any]] | None:
    """The store's rows (those whose hashes start with the prefixes given:
    a prefix matching none is a StoreError naming the hashes there are);
    None (said on stderr) if there is no store, [] (said too) if it holds no
    run. The store is opened read-only: an empty or foreign file is refused,
    never made into a store."""
    from pathlib import Path

    from mapfocus.experiments.store import ResultStore

    if not Path(db).is_file():
        print(f"mapfocus {command}: error: no results store at {db}", file=sys.stderr)
        return None
    with ResultStore(db, readonly=True) as store:
        rows = store.rows()
        if rows:
            store.match_hashes(content_hash, code_hash)
    if not rows:
        print(f"mapfocus {command}: error: {db} holds no runs", file=sys.stderr)
    return rows


def _cmd_plot(args: argparse.Namespace) -> int:
    from mapfocus.experiments.figures import plot_all

    rows: list[dict[str, Any]] = []
    for db in args.db:  # several stores: each group drawn apart, and the atlas of all
        got = _store_rows(db, "plot")
        if not got:
            return EXIT_USAGE if got is None else EXIT_INVALID
        rows += got
    for path in plot_all(rows, args.output):
        print(f"wrote {path}")
    return EXIT_OK


def _cmd_report(args: argparse.Namespace) -> int:
    from mapfocus.experiments.report import report

    # Several stores (one per sweep) are read together: their runs keep their
    # own (content, code) groups, and the verdict table spans them all.
    rows: list[dict[str, Any]] = []
    for db in args.db:
        got = _store_rows(db, "report", *((args.content_hash, args.code_hash)
                                           if len(args.db) == 1 else (None, None)))
        if not got:
            return EXIT_USAGE if got is None else EXIT_INVALID
        rows += got
    if not any((args.content_hash is None or str(r["content_hash"]).startswith(args.content_hash))
               and (args.code_hash is None or str(r["code_hash"]).startswith(args.code_hash))
               for r in rows):
        print("mapfocus report: error: no run of these stores has the hashes given",
              file=sys.stderr)
        return EXIT_INVALID
    text = report(rows, content_hash=args.content_hash, code_hash=args.code_hash)
    if args.output:
        from mapfocus.outputs import make_parent

        with open(make_parent(args.output), "w", encoding="utf-8") as f:
            f.write(text)
        print(f"wrote {args.output}")
    else:
        print(text)
    return EXIT_OK


def _cmd_robustness(args: argparse.Namespace) -> int:
    from mapfocus.experiments.robustness import robustness_table

    # Read-only; a --code-hash prefix matching no run is a StoreError (exit 1).
    rows = _store_rows(args.db, "robustness", None, args.code_hash)
    if not rows:
        return EXIT_USAGE if rows is None else EXIT_INVALID
    # No baseline, several code hashes, ...: RobustnessError, exit 1.
    text = robustness_table(rows, baseline=args.baseline, code_hash=args.code_hash,
                            stall_s=args.stall)
    if args.output:
        from mapfocus.outputs import make_parent

        with open(make_parent(args.output), "w", encoding="utf-8") as f:
            f.write(text)
        print(f"wrote {args.output}")
    else:
        print(text, end="")
    return EXIT_OK


def _cmd_store_check(args: argparse.Namespace) -> int:
    from pathlib import Path

    from mapfocus.experiments.store import ResultStore

    if not Path(args.db).is_file():
        print(f"mapfocus store: error: no results store at {args.db}", file=sys.stderr)
        return EXIT_USAGE
    with ResultStore(args.db, readonly=True) as store:  # a damaged one: StoreError, exit 1
        # Opening ran the quick check; here SQLite's full one too (indexes).
        whole = store.check()
        groups, n = store.groups(), len(store)
    if whole != "ok":
        print(f"mapfocus store: error: {args.db}: SQLite's integrity check: "
              f"{' '.join(whole.split())[:300]}", file=sys.stderr)
        return EXIT_INVALID
    print(f"{args.db}: sound, {n} runs")
    for g in groups:
        print(f"  {g['scenario']}: {g['runs']} runs (content hash {g['content_hash'][:16]}, "
              f"code hash {g['code_hash'][:16]})")
    return EXIT_OK


def _cmd_store_salvage(args: argparse.Namespace) -> int:
    from mapfocus.experiments.store import salvage

    done = salvage(args.db, args.new)
    print(f"{args.new}: {done.runs} runs salvaged ({done.lost} unreadable row(s) left out; "
          f"{done.bundles} bundles, {done.codes} code identities)")
    return EXIT_OK


def _int_list(text: str) -> list[int]:
    from mapfocus.experiments.sweep import parse_int_list

    _bounded_list(text)
    try:
        values = parse_int_list(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    if any(v < 1 for v in values):
        raise argparse.ArgumentTypeError(f"team sizes must be >= 1: {text!r}")
    if any(v > MAX_COUNT for v in values):
        raise argparse.ArgumentTypeError(f"team sizes must be <= {MAX_COUNT}: {text!r}")
    return values


def _seed_list(text: str) -> list[int]:
    from mapfocus.experiments.sweep import parse_seeds

    _bounded_list(text, n_means_1_to_n=True)
    try:
        return parse_seeds(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _focus_list(text: str) -> list[str]:
    values = [v.strip() for v in text.split(",")]
    bad = [v for v in values if v not in ("on", "off")]
    if bad:
        raise argparse.ArgumentTypeError(f"focus values are on and off, not {bad[0]!r}")
    return list(dict.fromkeys(values))


def _unit_float_list(text: str) -> list[float]:
    return list(dict.fromkeys(_unit_float(v.strip()) for v in text.split(",")))


def _positive_int(text: str) -> int:
    value = _int_arg(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1: {value}")
    return value


def _focus_exempt(text: str | None, scenario: Any) -> list[str] | None:
    """``run --focus-exempt A,B``: object types the scenario's rule file
    declares, as the file's own ``ablation.focus_exempt`` must be (a
    ``ValueError`` with a did-you-mean otherwise)."""
    if text is None:
        return None
    from mapfocus.experiments.overrides import check_focus_exempt, parse_override
    from mapfocus.lang.rules import load_rules

    try:
        names: list[str] = parse_override("focus_exempt", text)
    except ValueError:
        raise ValueError(f"--focus-exempt {text}: expected object types, comma-separated "
                         "(e.g. item,robot)") from None
    check_focus_exempt(names, load_rules(scenario.rules).types.object_types,
                       flag="--focus-exempt")
    return names


def _assignment(text: str) -> tuple[str, Any]:
    """``--set NAME=VALUE``: the value stays text (a ``RawValue``) until the
    sweep is planned, where it is typed by the parameter it sets
    (:mod:`mapfocus.experiments.overrides`): ``focus_exempt=item`` is
    ``["item"]``, ``items=2.5`` is refused."""
    from mapfocus.experiments.overrides import RawValue

    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    return name.strip(), RawValue(value.strip())


def _variation(text: str) -> tuple[str, list[Any]]:
    """``--vary NAME=V1,V2``: values split at the commas outside brackets
    (``focus_exempt=[item,robot],[]`` varies over two lists), each typed
    like ``--set``'s."""
    from mapfocus.experiments.overrides import RawValue, split_values

    name, sep, values = text.partition("=")
    if not sep or not name.strip() or not values.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=V1,V2,..., got {text!r}")
    return name.strip(), [RawValue(v) for v in split_values(values)]


def _dask_address(text: str) -> str:
    """``--dask``: ``local``, or a scheduler's address ``[tcp://]HOST:PORT``
    (other Dask schemes too), checked before anything runs."""
    import re

    m = re.fullmatch(r"(?:(tcp|tls|ucx|ws|wss|inproc)://)?(\[[0-9A-Fa-f:.]+\]|[^\s:/\[\]]+)"
                     r":([0-9]{1,5})", text.strip())
    if text.strip() == "local" or (m is not None and 0 < int(m.group(3)) < 65536):
        return text.strip()
    raise argparse.ArgumentTypeError(
        f"expected 'local' or a Dask scheduler address tcp://HOST:PORT, not {text!r}")


def _duration(text: str) -> float:
    """Simulated seconds: a finite number > 0 (0, negative, nan and inf
    would simulate nothing or never end)."""
    return _finite_positive(text, unit=" of seconds")


def build_parser() -> argparse.ArgumentParser:
    from mapfocus import __version__
    from mapfocus.outputs import dir_arg, file_arg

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
    p.add_argument("--seed", type=_seed, default=1)
    p.add_argument("--duration", type=_duration, default=20.0, help="simulated seconds")
    p.add_argument("--focus", choices=("on", "off"), default="on")
    p.add_argument("--strength", type=_unit_float, default=None)
    p.set_defaults(func=_cmd_demo)

    p = sub.add_parser("bench", help="benchmarks, side by side with their baselines")
    bsub = p.add_subparsers(dest="bench", required=True, metavar="BENCH")
    b = bsub.add_parser("focus", help="Map Focuser: full pass, refocus, memory, small maps")
    b.add_argument("--quick", action="store_true", help="small sizes (a smoke run)")
    b.add_argument("--json", action="store_true")
    b.add_argument("--seed", type=_seed, default=7)
    b.set_defaults(func=_cmd_bench)
    b = bsub.add_parser("tick", help="per-robot tick: lean compiled trees vs stock py_trees")
    b.add_argument("--quick", action="store_true", help="1 and 10 robots, few repeats")
    b.add_argument("--json", action="store_true")
    b.add_argument("--seed", type=_seed, default=7)
    b.set_defaults(func=_cmd_bench_tick)
    b = bsub.add_parser("sweep", help="sweep runs/s, 1 worker vs all cores; overhead per run")
    b.add_argument("--quick", action="store_true", help="2 seeds of 30 s runs (a smoke run)")
    b.add_argument("--workers", type=_workers, default=None, help="default: one per core")
    b.add_argument("--json", action="store_true")
    b.set_defaults(func=_cmd_bench_sweep)
    b = bsub.add_parser("sim", help="whole simulation: speed, where the time goes, floors")
    b.add_argument("--quick", action="store_true",
                   help="4 and 10 robots, 3 simulated s each (a smoke run)")
    b.add_argument("--robots", type=_robot_counts, default=None, metavar="N,N",
                   help="team sizes (default 4,10,100,1000)")
    b.add_argument("--json", action="store_true")
    b.add_argument("--seed", type=_seed, default=1)
    b.add_argument("--no-reference", action="store_true",
                   help="skip the reference engine's side-by-side run of each case")
    b.set_defaults(func=_cmd_bench_sim)

    p = sub.add_parser("run", help="run a scenario on the pymunk simulator")
    p.add_argument("scenario", metavar="SCENARIO", help="a scenario file (kind: scenario)")
    p.add_argument("--robots", type=_team_size, default=None,
                   help="team size (overrides the file)")
    p.add_argument("--items", type=_item_count, default=None, help="number of items (pucks)")
    p.add_argument("--seed", type=_seed, default=None)
    p.add_argument("--focus", choices=("on", "off"), default=None)
    p.add_argument("--strength", type=_unit_float, default=None, help="focus strength in [0, 1]")
    p.add_argument("--time-limit", type=_duration, default=None, help="simulated seconds")
    p.add_argument("--compute-rate", type=_finite_positive, default=None,
                   help="Selector work units per simulated second (default: free decisions)")
    p.add_argument("--focus-exempt", metavar="TYPES", default=None,
                   help="comma-separated object types focus never filters (ablation)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--out", metavar="DIR", type=dir_arg, default=None,
                   help="write trace.jsonl, state.jsonl.gz, focus.json and pictures here")
    p.add_argument("--animate", choices=("gif", "mp4"), default=None,
                   help="also write an animation (needs --out)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--engine", choices=("fast", "reference"), default="fast",
                   help="the simulation engine: fast (default) or reference, the slow "
                        "per-robot path the fast one is tested against (the same trace)")
    p.add_argument("--monitor", type=_port, nargs="?", const=1667, default=None,
                   metavar="BASE", help="serve every robot's tree to Groot2 while the run "
                   "steps: robot k on ports BASE+2k and BASE+2k+1 (default BASE: 1667)")
    p.add_argument("--bind", metavar="ADDR", default=None,
                   help="the address the monitor listens on (default: 127.0.0.1, this "
                        "machine only; * for every interface)")
    p.add_argument("--pace", type=_finite_positive, default=None, metavar="X",
                   help="X simulated seconds per wall second (default: 1 with --monitor, "
                        "else as fast as possible)")
    p.add_argument("--btlog", action="store_true",
                   help="also write a Groot2 .btlog per robot to DIR/btlog/ (needs --out)")
    p.add_argument("--mcap", metavar="FILE", type=file_arg("run.mcap"), default=None,
                   help="also write an MCAP file of the run, for Foxglove or Lichtblick "
                        "(docs/foxglove.md)")
    p.add_argument("--live", action="store_true",
                   help="serve the replay page while the run steps (at --pace, default 1), "
                        "then the finished run until Ctrl-C")
    p.add_argument("--port", type=_http_port, default=None, metavar="N",
                   help="the live page's port (default: 8765; 0: any free port)")
    p.add_argument("--live-exit", action="store_true",
                   help="with --live: stop serving when the run ends")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("replay", help="replay a run's --out folder on a local web page")
    p.add_argument("dir", metavar="DIR", help="a run's folder (mapfocus run ... --out DIR)")
    p.add_argument("--port", type=_http_port, default=8765, metavar="N",
                   help="the port (default: 8765; 0: any free port)")
    p.add_argument("--bind", metavar="ADDR", default="127.0.0.1",
                   help="the address to listen on (default: 127.0.0.1, this machine only; "
                        "* for every interface)")
    p.add_argument("--open", action="store_true", help="open the page in a browser")
    p.add_argument("--serve-for", type=_finite_positive, default=None, metavar="S",
                   help="stop after S seconds (default: serve until Ctrl-C)")
    p.set_defaults(func=_cmd_replay)

    p = sub.add_parser("mcap", help="write the MCAP file (Foxglove, Lichtblick) of a run's "
                       "--out folder")
    p.add_argument("dir", metavar="DIR", help="a run's folder ('mapfocus run --out DIR')")
    p.add_argument("-o", "--output", required=True, type=file_arg("run.mcap"),
                   help="the MCAP file to write")
    p.set_defaults(func=_cmd_mcap)

    p = sub.add_parser("monitor", help="watch a running 'run --monitor' team in the terminal")
    p.add_argument("base", type=_port, nargs="?", default=1667, metavar="BASE",
                   help="the base port the run serves on (default: 1667)")
    p.add_argument("--robots", type=_team_size, default=None, metavar="N",
                   help="how many robots (default: as many as answer, from BASE on)")
    p.add_argument("--host", default="127.0.0.1", help="where the run is (default: 127.0.0.1)")
    p.add_argument("--once", action="store_true", help="print one snapshot and exit")
    p.add_argument("--interval", type=_finite_positive, default=0.5, metavar="S",
                   help="seconds between two refreshes (default: 0.5)")
    p.add_argument("--timeout", type=_finite_positive, default=2.0, metavar="S",
                   help="seconds to wait for a robot's answer (default: 2)")
    p.set_defaults(func=_cmd_monitor)

    p = sub.add_parser("metrics", help="list the registered locality metrics")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_metrics)

    p = sub.add_parser("schema", help="print (or write) the JSON Schema of a file kind")
    p.add_argument("kind", nargs="?", choices=FILE_KINDS,
                   default="rules")
    p.add_argument("--out", metavar="PATH", type=file_arg("schema.json"), default=None,
                   help="write it to PATH (folders made as needed), e.g. the file a "
                        "'# yaml-language-server: $schema=PATH' comment names")
    p.set_defaults(func=_cmd_schema)

    p = sub.add_parser("graph", help="draw behaviours, the Selector's FSA, or a compiled tree")
    p.add_argument("file", metavar="FILE",
                   help="a behaviour or rule file (or a scenario, with --tree)")
    p.add_argument("-o", "--output", required=True, type=file_arg("graph.svg"),
                   help="OUT.svg, .png, .dot, .graphml or .json")
    p.add_argument("--what", choices=("behaviours", "fsa"), default=None,
                   help="for a rule file with a selector: draw its behaviours instead of its FSA")
    p.add_argument("--tree", metavar="NAME", default=None,
                   help="draw the compiled py_trees tree of a robot: for a scenario, NAME "
                        "is one of its robot types or robot ids (checked); for a rule "
                        "file, the label of the tree's root")
    p.add_argument("--protocol", metavar="NAME[:ROLE]", default=None,
                   help="draw one role of a protocol (protocols:) as an automaton; the "
                        "first role by default")
    p.add_argument("--title", default=None)
    p.set_defaults(func=_cmd_graph)

    p = sub.add_parser("export-xml", help="a robot's tree, or a behaviour file's HLB and CB "
                                          "roles, as BehaviorTree.CPP format-4 XML (Groot2)")
    p.add_argument("file", metavar="FILE", help="a rule file (with a selector: a robot's "
                   "whole tree), a behaviour file, or a scenario (with --robot)")
    which = p.add_mutually_exclusive_group()
    which.add_argument("--robot", metavar="ID", default=None,
                       help="the robot whose compiled tree to export: for a scenario one of "
                            "its robot types or ids (checked); for a rule file the tree's label")
    which.add_argument("--behaviour", metavar="NAME", default=None,
                       help="export only this HLB, CB (its roles) or LLB")
    p.add_argument("-o", "--output", default=None, type=file_arg("tree.xml"),
                   help="OUT.xml (default: standard output)")
    p.set_defaults(func=_cmd_export_xml)

    p = sub.add_parser("import-xml", help="a BehaviorTree.CPP format-4 tree as a mapfocus "
                                          "behaviour file (YAML)")
    p.add_argument("file", metavar="FILE.xml")
    p.add_argument("-o", "--output", default=None, type=file_arg("behaviours.yaml"),
                   help="OUT.yaml (default: standard output)")
    p.add_argument("--imports", metavar="FILE", nargs="+", default=[],
                   help="files for the behaviour file's imports: (those declaring the "
                        "protocols and messages its actions name), as paths from OUT.yaml")
    p.set_defaults(func=_cmd_import_xml)

    p = sub.add_parser("primitives",
                       help="the reference: every action, condition function, locality "
                            "metric and message kind, described whole")
    p.add_argument("rules", nargs="*", metavar="RULES",
                   help="rule files whose declared messages to list (default: the "
                        "package's mapfocus/data/messages.yaml)")
    shape = p.add_mutually_exclusive_group()
    shape.add_argument("--json", action="store_true")
    shape.add_argument("--markdown", action="store_true",
                       help="as a Markdown page (docs/reference.md is "
                            "'mapfocus primitives --builtin --markdown')")
    p.add_argument("--builtin", action="store_true",
                   help="the built-ins only, without installed plugins")
    p.set_defaults(func=_cmd_primitives)
    p = sub.add_parser("experiment",
                       help="sweep a scenario (team sizes x seeds x focus ...) into a results DB")
    p.add_argument("scenario", metavar="SCENARIO", help="a scenario file (kind: scenario)")
    p.add_argument("--team-sizes", type=_int_list, required=True, metavar="SIZES",
                   help="team sizes: a range 2-10 and/or a list 2,4,6")
    p.add_argument("--seeds", type=_seed_list, required=True, metavar="SEEDS",
                   help="N: seeds 1..N; or a range A-B or a list 3,5")
    p.add_argument("--focus", type=_focus_list, default=None, metavar="on,off",
                   help="focus conditions (default: the scenario file's)")
    p.add_argument("--strength", type=_unit_float_list, default=None, metavar="S1,S2",
                   help="focus strengths in [0, 1] (default: the scenario file's)")
    p.add_argument("--time-limit", type=_duration, default=None, metavar="T",
                   help="simulated seconds per run (default: the scenario file's)")
    p.add_argument("--vary", type=_variation, action="append", metavar="NAME=V1,V2",
                   help="also sweep another override, e.g. compute_rate=10,100 (repeatable)")
    p.add_argument("--set", type=_assignment, action="append", metavar="NAME=VALUE",
                   help="an override every run shares, e.g. items=6 (repeatable)")
    p.add_argument("--workers", type=_workers, default=None, metavar="N",
                   help="runs at once (default: one per core; 1: serially in this process)")
    p.add_argument("--dask", type=_dask_address, default=None, metavar="ADDRESS|local",
                   help="run on the Dask scheduler at ADDRESS (tcp://host:port), or on a "
                        "LocalCluster of --workers processes")
    p.add_argument("--db", default="results.sqlite", metavar="PATH",
                   help="the results store (default results.sqlite); runs already in it "
                        "are skipped")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_experiment)

    p = sub.add_parser("export", help="write a results DB's runs as CSV and Parquet")
    p.add_argument("db", metavar="DB", help="a results store written by mapfocus experiment")
    p.add_argument("-o", "--output", default=None, metavar="DIR", type=dir_arg,
                   help="where runs.csv and runs.parquet go (default: the DB's folder)")
    p.add_argument("--content-hash", default=None, metavar="HASH",
                   help="only the runs of this content hash")
    p.set_defaults(func=_cmd_export)

    p = sub.add_parser("reproduce", help="the Fig. 6 / Fig. 7 sweep, its figures and report")
    p.add_argument("scenario", metavar="SCENARIO", nargs="?", default="scenarios/foraging.yaml")
    p.add_argument("-o", "--output", default="results/reproduce", metavar="DIR", type=dir_arg,
                   help="results.sqlite, figures/ and report.md go here")
    p.add_argument("--quick", action="store_true",
                   help="team sizes 2-5, seeds 1-3, 600 s runs (minutes on 2 cores); "
                        "default: sizes 2-10, seeds 1-30, the scenario's time limit")
    p.add_argument("--team-sizes", type=_int_list, default=None, metavar="SIZES",
                   help="team sizes instead of the preset's: a range 2-10 and/or a list 2,4,6")
    p.add_argument("--seeds", type=_seed_list, default=None, metavar="SEEDS",
                   help="seeds instead of the preset's: N (1..N), a range A-B or a list 3,5")
    p.add_argument("--time-limit", type=_duration, default=None, metavar="T",
                   help="simulated seconds per run instead of the preset's")
    p.add_argument("--workers", type=_workers, default=None, metavar="N",
                   help="runs at once (default: one per core)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_reproduce)

    p = sub.add_parser("plot", help="Fig. 6, Fig. 7 and more from a results DB (PNG and SVG)")
    p.add_argument("db", metavar="DB", nargs="+",
                   help="results stores written by mapfocus experiment (one or more)")
    p.add_argument("-o", "--output", required=True, metavar="DIR", type=dir_arg)
    p.set_defaults(func=_cmd_plot)

    p = sub.add_parser("report", help="a Markdown report: tables and the paper's claims tested")
    p.add_argument("db", metavar="DB", nargs="+",
                   help="results stores written by mapfocus experiment (one or more)")
    p.add_argument("-o", "--output", default=None, metavar="FILE.md", type=file_arg("report.md"),
                   help="write the report here instead of printing it")
    p.add_argument("--content-hash", default=None, metavar="PREFIX",
                   help="only the runs of this content hash")
    p.add_argument("--code-hash", default=None, metavar="PREFIX",
                   help="only the runs of this code hash")
    p.set_defaults(func=_cmd_report)

    p = sub.add_parser("robustness", help="a Markdown table: each fault scenario against the "
                                          "fault-free runs (completion, stalls, paired times)")
    p.add_argument("db", metavar="DB", help="a results store written by mapfocus experiment")
    p.add_argument("--baseline", default="foraging", metavar="NAME",
                   help="the fault-free scenario's name (default: foraging)")
    p.add_argument("-o", "--output", default=None, metavar="FILE.md",
                   type=file_arg("robustness.md"), help="write the table here instead of "
                   "printing it")
    p.add_argument("--stall", type=_duration, default=60.0, metavar="S",
                   help="a timed-out run idle for more than S simulated seconds at its end "
                        "counts as a stall (default: 60)")
    p.add_argument("--code-hash", default=None, metavar="PREFIX",
                   help="only the runs of this code hash (needed when the store holds several)")
    p.set_defaults(func=_cmd_robustness)

    p = sub.add_parser("store", help="check a results DB, or salvage a damaged one")
    ssub = p.add_subparsers(dest="store", required=True, metavar="ACTION")
    s = ssub.add_parser("check", help="check a results DB whole (as every command opening "
                                      "one does) and list what it holds")
    s.add_argument("db", metavar="DB")
    s.set_defaults(func=_cmd_store_check)
    s = ssub.add_parser("salvage", help="copy the runs of a damaged results DB that still "
                                        "read back into a new DB")
    s.add_argument("db", metavar="DB", help="the damaged store (only read)")
    s.add_argument("new", metavar="NEW", help="the new store to write (must not exist)")
    s.set_defaults(func=_cmd_store_salvage)
    return parser


def _port(text: str) -> int:
    """A base port: an integer in [1, 65534] (a Groot2 server takes it and the next).

    >>> _port("1667")
    1667
    >>> _port("65535")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: a base port is in [1, 65534] (it and the next are used), not 65535
    """
    value = _int_arg(text)
    if not 1 <= value <= 65534:
        raise argparse.ArgumentTypeError(
            f"a base port is in [1, 65534] (it and the next are used), not {value}")
    return value


def _http_port(text: str) -> int:
    """A web page's port: an integer in [0, 65535] (0: any free port).

    >>> _http_port("0"), _http_port("8765")
    (0, 8765)
    >>> _http_port("65536")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: a port is in [0, 65535] (0: any free one), not 65536
    """
    value = _int_arg(text)
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"a port is in [0, 65535] (0: any free one), not {value}")
    return value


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
    except OSError as exc:
        if exc.filename is None:  # not a file the user named or the system refused
            print(f"mapfocus: internal error: {type(exc).__name__}: {exc} (please report "
                  "this)", file=sys.stderr)
            return EXIT_INTERNAL
        # A path checked when the command line was parsed (mapfocus.outputs)
        # can still fail when written (a disk full, a race, root on /proc):
        # the file and the reason, one line, never an internal error.
        print(f"mapfocus: error: {exc.filename}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_INVALID
    except ModuleNotFoundError as exc:
        # An optional package that a command needs and the install left out:
        # say which extra brings it (one line), not "internal error".
        from mapfocus.extras import missing_extra

        missing = missing_extra(exc)
        if missing is None:
            print(f"mapfocus: internal error: {type(exc).__name__}: {exc} (please report this)",
                  file=sys.stderr)
            return EXIT_INTERNAL
        print(f"mapfocus: error: {missing}", file=sys.stderr)
        return EXIT_INVALID
    except Exception as exc:  # the promise: never a traceback
        print(f"mapfocus: internal error: {type(exc).__name__}: {exc} (please report this)",
              file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
