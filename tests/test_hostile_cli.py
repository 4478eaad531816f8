"""The bad-invocations table: what a hostile (or hurried) user types, and what
``mapfocus`` must answer (issue 13, "Usage errors that end in an internal error").

Every row runs :func:`mapfocus.cli.main` in this process, under a 60 s alarm,
with stdout and stderr captured, and asserts the promise of ``mapfocus.cli``:
exit 1 (invalid input) or 2 (usage error), never 0 for a bad invocation and
never 3 (an internal error, kept for real bugs); no ``Traceback`` and no
"internal error" in the output; and the message names what is wrong (each
row's expected substrings, usually the flag and the problem).

The rows marked ``issue`` are the cases issue 13 names; the others are ours,
over every subcommand. Paths come from a folder made once for the module:
a file where a folder is wanted, a folder where a file is wanted, empty and
binary files, a named pipe, a unicode folder, a tiny results store, another
application's SQLite file, and a read-only place (a ``chmod 0o555`` folder;
for root, which ignores permissions, a path under ``/sys``, read-only even
for root).
"""

from __future__ import annotations

import os
import shlex
import signal
import sqlite3
import stat
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from types import FrameType

import pytest

from mapfocus.cli import main

ROOT = Path(__file__).resolve().parents[1]
TINY = "--robots 2 --time-limit 1 --quiet"  # a run of one simulated second
ALARM_S = 60


@dataclass(frozen=True)
class Case:
    """One bad invocation: ``argv`` with ``{NAME}`` placeholders (see
    :func:`places`) and the substrings its output must hold."""

    id: str
    argv: str
    expect: tuple[str, ...]
    issue: bool = False
    needs: str = ""  # a place that may be missing here ("RO", "FIFO"): skip without it
    slow: bool = False


def _c(id_: str, argv: str, *expect: str, issue: bool = False, slow: bool = False) -> Case:
    needs = next((n for n in ("RO", "FIFO") if "{" + n + "}" in argv), "")
    return Case(id_, argv, expect, issue, needs, slow)


# -- the cases issue 13 names ------------------------------------------------------------
ISSUE = [
    # output paths: read-only filesystem, a file where a folder is wanted (or a
    # folder where a file is), a missing parent that cannot be made
    _c("run-out-readonly", "run {S} --out {RO}/out " + TINY, "--out", "not writable", issue=True),
    _c("run-out-file", "run {S} --out {TXT} " + TINY, "--out", "is a file, not a folder",
       issue=True),
    _c("run-out-parent-file", "run {S} --out {TXT}/run " + TINY, "--out", "cannot be made",
       issue=True),
    _c("run-out-parent-readonly", "run {S} --out {RO}/a/b " + TINY, "--out", "not writable",
       issue=True),
    _c("plot-o-readonly", "plot {DB} -o {RO}/figs", "--output", "not writable", issue=True),
    _c("plot-o-file", "plot {DB} -o {TXT}", "--output", "is a file, not a folder", issue=True),
    _c("plot-o-parent-file", "plot {DB} -o {TXT}/figs", "--output", "cannot be made",
       issue=True),
    _c("report-o-readonly", "report {DB} -o {RO}/report.md", "--output", "not writable",
       issue=True),
    _c("report-o-dir", "report {DB} -o {DIR}", "--output", "is a folder, not a file",
       issue=True),
    _c("report-o-parent-file", "report {DB} -o {TXT}/report.md", "--output", "cannot be made",
       issue=True),
    _c("export-o-readonly", "export {DB} -o {RO}/csv", "--output", "not writable", issue=True),
    _c("export-o-file", "export {DB} -o {TXT}", "--output", "is a file, not a folder",
       issue=True),
    _c("export-o-parent-file", "export {DB} -o {TXT}/csv", "--output", "cannot be made",
       issue=True),
    _c("graph-o-readonly", "graph {R} -o {RO}/g.svg", "--output", "not writable", issue=True),
    _c("graph-o-dir", "graph {R} -o {DIR}", "--output", "is a folder, not a file", issue=True),
    _c("graph-o-parent-file", "graph {R} -o {TXT}/g.svg", "--output", "cannot be made",
       issue=True),
    _c("run-seed-negative", "run {S} --seed -1 " + TINY, "--seed", ">= 0", issue=True),
    _c("set-items-lots", "experiment {S} --team-sizes 2 --seeds 1 --set items=lots --db {T}/x.db",
       "items", "lots", issue=True),
    _c("set-items-fraction",
       "experiment {S} --team-sizes 2 --seeds 1 --set items=2.5 --db {T}/x.db", "items", "2.5",
       issue=True),
    _c("set-compute-rate-list",
       "experiment {S} --team-sizes 2 --seeds 1 --set compute_rate=[1,2] --db {T}/x.db",
       "compute_rate", issue=True),
    _c("vary-compute-rate-words",
       "experiment {S} --team-sizes 2 --seeds 1 --vary compute_rate=a,b --db {T}/x.db",
       "compute_rate", issue=True),
    _c("dask-banana", "experiment {S} --team-sizes 2 --seeds 1 --dask banana --db {T}/x.db",
       "--dask", "banana", issue=True),
    _c("report-content-hash-none", "report {DB} --content-hash deadbeef", "deadbeef", issue=True),
    _c("export-content-hash-none", "export {DB} --content-hash deadbeef -o {T}/csv", "deadbeef",
       issue=True),
    _c("run-time-limit-0", "run {S} --robots 2 --quiet --time-limit 0", "--time-limit",
       issue=True),
    _c("run-time-limit-negative", "run {S} --robots 2 --quiet --time-limit -5", "--time-limit",
       issue=True),
    _c("run-time-limit-nan", "run {S} --robots 2 --quiet --time-limit nan", "--time-limit",
       issue=True),
    _c("run-time-limit-inf", "run {S} --robots 2 --quiet --time-limit inf", "--time-limit",
       issue=True),
    _c("run-time-limit-below-a-step", "run {S} --robots 2 --quiet --time-limit 1e-9",
       "shorter than one time step"),
    _c("demo-duration-inf", "demo --duration inf", "--duration", issue=True),
    _c("run-focus-exempt-unknown", "run {S} --focus-exempt gizmo " + TINY, "gizmo", issue=True),
    # slow: the layout tries for seconds before it gives up (10 s of the file's 25)
    _c("run-500-robots", "run {S} --robots 500 --time-limit 1 --quiet", "500 robots",
       issue=True, slow=True),
    _c("run-900-items", "run {S} --robots 2 --items 900 --time-limit 1 --quiet", "900 items",
       issue=True, slow=True),
    _c("plot-empty-store", "plot {EMPTY} -o {T}/figs", "empty", issue=True),
    _c("report-empty-store", "report {EMPTY}", "empty", issue=True),
    _c("experiment-foreign-db", "experiment {S} --team-sizes 2 --seeds 1 --db {FOREIGN} "
       "--time-limit 1 --workers 1 --quiet", "foreign.sqlite", issue=True),
    _c("report-foreign-db", "report {FOREIGN}", "foreign.sqlite", issue=True),
]

# -- ours, command by command ----------------------------------------------------------------
OURS = [
    # the command line as a whole
    _c("no-command", "", "required"),
    _c("unknown-command", "nope", "invalid choice"),
    _c("unknown-global-flag", "--nope", "required: COMMAND"),
    _c("command-typo", "valdate {R}", "invalid choice"),
    # validate
    _c("validate-no-path", "validate", "required"),
    _c("validate-format-xml", "validate --format xml {R}", "--format", "invalid choice"),
    _c("validate-missing", "validate {T}/missing.yaml", "missing.yaml"),
    _c("validate-empty-path", "validate ''", "no such file"),
    _c("validate-binary", "validate {BIN}", "error"),
    _c("validate-empty-file", "validate {EMPTY}", "error"),
    _c("validate-dir-without-yaml", "validate {DIR}", "adir"),
    _c("validate-unicode-missing", "validate {UNI}/nope.yaml", "nope.yaml"),
    _c("validate-fifo", "validate {FIFO}", "error"),
    _c("validate-unknown-flag", "validate --strict {R}", "unrecognized arguments"),
    # demo
    _c("demo-seed-negative", "demo --seed -1 --duration 1", "--seed", ">= 0"),
    _c("demo-seed-word", "demo --seed x", "--seed", "not an integer"),
    _c("demo-seed-fraction", "demo --seed 1.5", "--seed", "not an integer"),
    _c("demo-duration-0", "demo --duration 0", "--duration"),
    _c("demo-duration-negative", "demo --duration -1", "--duration"),
    _c("demo-duration-nan", "demo --duration nan", "--duration"),
    _c("demo-duration-1e999", "demo --duration 1e999", "--duration"),
    _c("demo-duration-word", "demo --duration soon", "--duration"),
    _c("demo-strength-negative", "demo --strength -0.1", "--strength", "[0, 1]"),
    _c("demo-strength-2", "demo --strength 2", "--strength", "[0, 1]"),
    _c("demo-strength-nan", "demo --strength nan", "--strength", "[0, 1]"),
    _c("demo-focus-maybe", "demo --focus maybe", "--focus", "invalid choice"),
    _c("demo-rules-missing", "demo --rules {T}/missing.yaml", "missing.yaml", "file-unreadable"),
    _c("demo-rules-dir", "demo --rules {DIR}", "file-unreadable"),
    _c("demo-rules-empty", "demo --rules {EMPTY}", "yaml-empty"),
    _c("demo-rules-binary", "demo --rules {BIN}", "yaml-not-text"),
    _c("demo-rules-scenario", "demo --rules {S}", "unknown-kind"),
    _c("demo-rules-fifo", "demo --rules {FIFO}", "yaml-empty"),
    _c("demo-unknown-flag", "demo --robots 3", "unrecognized arguments"),
    # bench
    _c("bench-no-bench", "bench", "required"),
    _c("bench-unknown", "bench nope", "invalid choice"),
    _c("bench-focus-seed-negative", "bench focus --quick --seed -1", "--seed", ">= 0"),
    _c("bench-focus-seed-word", "bench focus --seed seven", "--seed", "not an integer"),
    _c("bench-tick-seed-negative", "bench tick --quick --seed -5", "--seed", ">= 0"),
    _c("bench-sim-seed-negative", "bench sim --quick --robots 4 --seed -1", "--seed", ">= 0"),
    _c("bench-sim-robots-0", "bench sim --robots 0", "--robots", ">= 1"),
    _c("bench-sim-robots-negative", "bench sim --robots 4,-1", "--robots", ">= 1"),
    _c("bench-sim-robots-float", "bench sim --robots 1e3", "--robots", "team sizes like"),
    _c("bench-sim-robots-empty", "bench sim --robots ''", "--robots", "team sizes like"),
    _c("bench-sim-robots-huge", "bench sim --quick --robots 1,99999999", "--robots", "<= 100000"),
    _c("bench-sweep-workers-0", "bench sweep --quick --workers 0", "--workers", ">= 1"),
    _c("bench-sweep-workers-negative", "bench sweep --quick --workers -1", "--workers", ">= 1"),
    _c("bench-sweep-workers-word", "bench sweep --workers all", "--workers", "not an integer"),
    _c("bench-sweep-workers-huge", "bench sweep --quick --workers 100000", "--workers",
       "at most"),
    _c("bench-focus-unknown-flag", "bench focus --robots 3", "unrecognized arguments"),
    # run: the scenario file
    _c("run-no-scenario", "run", "required"),
    _c("run-missing", "run {T}/missing.yaml", "missing.yaml", "file-unreadable"),
    _c("run-dir", "run {DIR}", "file-unreadable"),
    _c("run-empty-file", "run {EMPTY}", "yaml-empty"),
    _c("run-binary", "run {BIN}", "yaml-not-text"),
    _c("run-fifo", "run {FIFO}", "yaml-empty"),
    _c("run-rules-file", "run {R}", "wrong-kind"),
    _c("run-behaviour-file", "run {B}", "wrong-kind"),
    _c("run-text-file", "run {TXT}", "error"),
    _c("run-unicode-missing", "run {UNI}/scénario.yaml", "scénario.yaml"),
    _c("run-unicode-dir", "run {UNI}", "file-unreadable"),
    # run: numbers
    _c("run-robots-0", "run {S} --robots 0", "--robots", "[1, 100000]"),
    _c("run-robots-negative", "run {S} --robots -3", "--robots", "[1, 100000]"),
    _c("run-robots-fraction", "run {S} --robots 1.5", "--robots", "not an integer"),
    _c("run-robots-word", "run {S} --robots many", "--robots", "not an integer"),
    _c("run-robots-huge", "run {S} --robots 99999999999999999999", "--robots", "[1, 100000]"),
    _c("run-robots-exponent", "run {S} --robots 1e3", "--robots", "not an integer"),
    _c("run-items-negative", "run {S} --items -1", "--items", "[0, 100000]"),
    _c("run-items-word", "run {S} --items lots", "--items", "not an integer"),
    _c("run-items-huge", "run {S} --items 1000000000", "--items", "[0, 100000]"),
    _c("run-seed-nan", "run {S} --seed nan", "--seed", "not an integer"),
    _c("run-seed-fraction", "run {S} --seed 1.5", "--seed", "not an integer"),
    _c("run-strength-nan", "run {S} --strength nan", "--strength", "[0, 1]"),
    _c("run-strength-2", "run {S} --strength 2", "--strength", "[0, 1]"),
    _c("run-strength-1e999", "run {S} --strength 1e999", "--strength", "[0, 1]"),
    _c("run-strength-word", "run {S} --strength full", "--strength", "not a number"),
    _c("run-compute-rate-0", "run {S} --compute-rate 0", "--compute-rate", "finite number > 0"),
    _c("run-compute-rate-negative", "run {S} --compute-rate -1", "--compute-rate",
       "finite number > 0"),
    _c("run-compute-rate-nan", "run {S} --compute-rate nan", "--compute-rate",
       "finite number > 0"),
    _c("run-compute-rate-inf", "run {S} --compute-rate inf", "--compute-rate",
       "finite number > 0"),
    _c("run-compute-rate-1e999", "run {S} --compute-rate 1e999", "--compute-rate",
       "finite number > 0"),
    _c("run-compute-rate-word", "run {S} --compute-rate fast", "--compute-rate", "not a number"),
    _c("run-time-limit-1e999", "run {S} --robots 2 --quiet --time-limit 1e999", "--time-limit"),
    _c("run-time-limit-word", "run {S} --time-limit long", "--time-limit"),
    # run: choices, conflicts and outputs
    _c("run-focus-maybe", "run {S} --focus maybe", "--focus", "invalid choice"),
    _c("run-engine-bogus", "run {S} --engine turbo", "--engine", "invalid choice"),
    _c("run-animate-without-out", "run {S} --animate gif " + TINY, "--animate needs --out"),
    _c("run-animate-avi", "run {S} --animate avi --out {T}/o", "--animate", "invalid choice"),
    _c("run-out-empty", "run {S} --out '' " + TINY, "--out", "empty path"),
    _c("run-out-readonly-root", "run {S} --out {RO} " + TINY, "--out", "not writable"),
    _c("run-out-trace-is-a-folder", "run {S} --out {TRACEDIR} " + TINY, "--out",
       "trace.jsonl", "is a folder"),
    _c("run-out-picture-is-a-folder", "run {S} --out {PICSDIR} " + TINY, "--out",
       "arena.png", "is a folder"),
    _c("run-unknown-flag", "run {S} --team 3", "unrecognized arguments"),
    _c("run-two-scenarios", "run {S} {S}", "unrecognized arguments"),
    # run: the Groot2 monitor, .btlog, pacing (issue 14)
    _c("run-monitor-port-0", "run {S} --monitor 0 " + TINY, "--monitor", "[1, 65534]"),
    _c("run-monitor-port-huge", "run {S} --monitor 70000 " + TINY, "--monitor", "[1, 65534]"),
    _c("run-monitor-port-word", "run {S} --monitor groot " + TINY, "--monitor",
       "not an integer"),
    _c("run-monitor-team-past-65535", "run {S} --monitor 65533 " + TINY, "--monitor",
       "past 65535"),
    _c("run-monitor-bad-address", "run {S} --monitor 1667 --bind 300.1.1.1 " + TINY,
       "cannot listen on 300.1.1.1"),
    _c("run-monitor-empty-address", "run {S} --monitor --bind '' " + TINY, "--bind",
       "an address is needed"),
    _c("run-bind-without-monitor", "run {S} --bind 0.0.0.0 " + TINY, "--bind needs --monitor"),
    _c("run-pace-0", "run {S} --pace 0 " + TINY, "--pace", "finite number > 0"),
    _c("run-pace-negative", "run {S} --pace -2 " + TINY, "--pace", "finite number > 0"),
    _c("run-pace-nan", "run {S} --pace nan " + TINY, "--pace", "finite number > 0"),
    _c("run-pace-inf", "run {S} --pace inf " + TINY, "--pace", "finite number > 0"),
    _c("run-btlog-without-out", "run {S} --btlog " + TINY, "--btlog needs --out"),
    _c("run-btlog-folder-is-a-file", "run {S} --btlog --out {BTLOGFILE} " + TINY, "--out",
       "btlog", "is a file"),
    _c("monitor-port-0", "monitor 0 --once", "[1, 65534]"),
    _c("monitor-port-word", "monitor groot --once", "not an integer"),
    _c("monitor-robots-0", "monitor --robots 0 --once", "--robots", "[1, 100000]"),
    _c("monitor-interval-0", "monitor --interval 0 --once", "--interval", "finite number > 0"),
    _c("monitor-timeout-nan", "monitor --timeout nan --once", "--timeout", "finite number > 0"),
    _c("monitor-nobody-there", "monitor 9 --once --timeout 0.2", "no Groot2 server answers",
       "tcp://127.0.0.1:9"),
    # replay, run --live: the browser replay (issue 15)
    _c("replay-missing-folder", "replay {T}/nothing", "no such folder"),
    _c("replay-a-file", "replay {TXT}", "not a folder"),
    _c("replay-not-a-run-folder", "replay {DIR}", "not a run folder", "no trace.jsonl"),
    _c("replay-trace-is-a-folder", "replay {TRACEDIR}", "not a run folder"),
    _c("replay-damaged-trace", "replay {BADRUN}", "trace.jsonl:1: damaged trace"),
    _c("replay-no-folder", "replay", "the following arguments are required: DIR"),
    _c("replay-port-huge", "replay {DIR} --port 70000", "--port", "[0, 65535]"),
    _c("replay-port-word", "replay {DIR} --port web", "--port", "not an integer"),
    _c("replay-empty-address", "replay {DIR} --bind ''", "--bind", "an address is needed"),
    _c("replay-serve-for-0", "replay {DIR} --serve-for 0", "--serve-for", "finite number > 0"),
    _c("run-port-without-live", "run {S} --port 8000 " + TINY, "--port needs --live"),
    _c("run-live-exit-without-live", "run {S} --live-exit " + TINY, "--live-exit needs --live"),
    _c("run-live-port-huge", "run {S} --live --port 70000 " + TINY, "--port", "[0, 65535]"),
    _c("run-live-bad-address", "run {S} --live --port 0 --bind 300.1.1.1 " + TINY,
       "cannot listen on 300.1.1.1"),
    # run --mcap, mcap: MCAP files for Foxglove (issue 15)
    _c("run-mcap-dir", "run {S} --mcap {DIR} " + TINY, "--mcap", "is a folder, not a file"),
    _c("run-mcap-empty", "run {S} --mcap '' " + TINY, "--mcap", "empty path"),
    _c("run-mcap-parent-file", "run {S} --mcap {TXT}/run.mcap " + TINY, "--mcap",
       "cannot be made"),
    _c("run-mcap-readonly", "run {S} --mcap {RO}/run.mcap " + TINY, "--mcap", "not writable"),
    _c("mcap-no-output", "mcap {DIR}", "required", "--output"),
    _c("mcap-no-folder", "mcap -o {T}/run.mcap", "required", "DIR"),
    _c("mcap-missing-folder", "mcap {T}/nothing -o {T}/run.mcap", "nothing", "no such folder"),
    _c("mcap-a-file", "mcap {TXT} -o {T}/run.mcap", "notes.txt", "not a folder"),
    _c("mcap-not-a-run-folder", "mcap {DIR} -o {T}/run.mcap", "not a run's folder",
       "no trace.jsonl"),
    _c("mcap-trace-is-a-folder", "mcap {TRACEDIR} -o {T}/run.mcap", "no trace.jsonl"),
    _c("mcap-o-dir", "mcap {DIR} -o {DIR}", "--output", "is a folder, not a file"),
    _c("mcap-o-readonly", "mcap {DIR} -o {RO}/run.mcap", "--output", "not writable"),
    # metrics, schema
    _c("metrics-extra-arg", "metrics extra", "unrecognized arguments"),
    _c("metrics-unknown-flag", "metrics --yaml", "unrecognized arguments"),
    _c("schema-unknown-kind", "schema scenarios", "invalid choice"),
    _c("schema-out-empty", "schema --out ''", "--out", "empty path"),
    _c("schema-out-dir", "schema rules --out {DIR}", "--out", "is a folder, not a file"),
    _c("schema-out-parent-file", "schema --out {TXT}/rules.json", "--out", "cannot be made"),
    _c("schema-out-readonly", "schema --out {RO}/rules.json", "--out", "not writable"),
    _c("schema-out-trailing-slash", "schema --out {T}/schemas/", "--out", "name a file"),
    # graph
    _c("graph-no-output", "graph {R}", "required", "--output"),
    _c("graph-missing-file", "graph {T}/missing.yaml -o {T}/g.svg", "file-unreadable"),
    _c("graph-empty-file", "graph {EMPTY} -o {T}/g.svg", "yaml-empty"),
    _c("graph-binary", "graph {BIN} -o {T}/g.svg", "yaml-not-text"),
    _c("graph-dir", "graph {DIR} -o {T}/g.svg", "file-unreadable"),
    _c("graph-fifo", "graph {FIFO} -o {T}/g.svg", "yaml-empty"),
    _c("graph-scenario-without-tree", "graph {S} -o {T}/g.svg", "graph-scenario"),
    _c("graph-scenario-unknown-tree", "graph {S} --tree pilot -o {T}/g.svg", "unknown-robot",
       "pilot"),
    _c("graph-nothing-to-draw", "graph {RF} -o {T}/g.svg", "nothing-to-draw"),
    _c("graph-protocols-only", "graph {RECRUIT} -o {T}/g.svg", "nothing-to-draw",
       "--protocol recruit"),
    _c("graph-tree-without-selector", "graph {RF} --tree r1 -o {T}/g.svg", "no selector"),
    _c("graph-behaviours-tree", "graph {B} --tree r1 -o {T}/g.svg", "no selector"),
    _c("graph-unknown-protocol", "graph {R} --protocol handshake -o {T}/g.svg",
       "unknown-protocol", "handshake"),
    _c("graph-empty-protocol", "graph {R} --protocol : -o {T}/g.svg", "unknown-protocol"),
    _c("graph-unknown-role", "graph {R} --protocol recruit:boss -o {T}/g.svg", "unknown-role",
       "boss"),
    _c("graph-what-bogus", "graph {R} --what trees -o {T}/g.svg", "--what", "invalid choice"),
    _c("graph-o-unknown-suffix", "graph {R} -o {T}/g.bogus", "unknown suffix"),
    _c("graph-o-no-suffix", "graph {R} -o {T}/graph", "unknown suffix"),
    _c("graph-o-mp4", "graph {R} -o {T}/g.mp4", "unknown suffix"),
    _c("graph-o-empty", "graph {R} -o ''", "--output", "empty path"),
    _c("graph-o-trailing-slash", "graph {R} -o {DIR}/", "--output", "is a folder"),
    _c("graph-o-unicode-parent-file", "graph {R} -o {UNI}/fichier.txt/g.svg", "--output",
       "cannot be made"),
    # export-xml, import-xml (issue 14)
    _c("export-xml-missing", "export-xml {T}/missing.yaml", "missing.yaml"),
    _c("export-xml-binary", "export-xml {BIN}", "yaml-not-text"),
    _c("export-xml-scenario-no-robot", "export-xml {S}", "export-scenario", "--robot"),
    _c("export-xml-unknown-robot", "export-xml {S} --robot r99", "unknown-robot", "r99"),
    _c("export-xml-unknown-behaviour", "export-xml {B} --behaviour GET-ITM", "GET-ITEM"),
    _c("export-xml-both", "export-xml {B} --robot r1 --behaviour GET-ITEM", "not allowed"),
    _c("export-xml-o-dir", "export-xml {R} -o {DIR}", "--output", "is a folder, not a file"),
    _c("export-xml-focus-only", "export-xml {RF}", "nothing-to-export"),
    _c("import-xml-missing", "import-xml {T}/missing.xml", "cannot read"),
    _c("import-xml-binary", "import-xml {BIN}", "btcpp-xml"),
    _c("import-xml-yaml", "import-xml {R}", "btcpp-xml", "not well-formed"),
    _c("import-xml-empty", "import-xml {TXT}", "btcpp-xml"),
    _c("import-xml-o-dir", "import-xml {R} -o {DIR}", "--output", "is a folder, not a file"),
    _c("import-xml-no-file", "import-xml", "the following arguments are required"),
    # primitives
    _c("primitives-missing", "primitives {T}/missing.yaml", "file-unreadable"),
    _c("primitives-empty", "primitives {EMPTY}", "yaml-empty"),
    _c("primitives-binary", "primitives {BIN}", "yaml-not-text"),
    _c("primitives-scenario", "primitives {S}", "unknown-kind"),
    _c("primitives-dir", "primitives {DIR}", "file-unreadable"),
    _c("primitives-json-and-markdown", "primitives --json --markdown", "not allowed with"),
    _c("primitives-unknown-flag", "primitives --html", "unrecognized arguments"),
    # experiment: arguments
    _c("experiment-no-seeds", "experiment {S} --team-sizes 2", "required", "--seeds"),
    _c("experiment-no-team-sizes", "experiment {S} --seeds 2", "required", "--team-sizes"),
    _c("experiment-team-sizes-0", "experiment {S} --team-sizes 0 --seeds 1", "--team-sizes",
       ">= 1"),
    _c("experiment-team-sizes-word", "experiment {S} --team-sizes a --seeds 1", "--team-sizes",
       "not an integer"),
    _c("experiment-team-sizes-empty-range", "experiment {S} --team-sizes 5-2 --seeds 1",
       "--team-sizes", "empty range"),
    _c("experiment-team-sizes-huge", "experiment {S} --team-sizes 99999999999 --seeds 1",
       "--team-sizes", "<= 100000"),
    _c("experiment-team-sizes-huge-range", "experiment {S} --team-sizes 1-99999999999 --seeds 1",
       "--team-sizes", "more than 10000"),
    _c("experiment-seeds-0", "experiment {S} --team-sizes 2 --seeds 0", "--seeds", ">= 1"),
    _c("experiment-seeds-negative", "experiment {S} --team-sizes 2 --seeds -1", "--seeds"),
    _c("experiment-seeds-empty-range", "experiment {S} --team-sizes 2 --seeds 5-1", "--seeds",
       "empty range"),
    _c("experiment-seeds-huge", "experiment {S} --team-sizes 2 --seeds 99999999999", "--seeds",
       "more than 10000"),
    _c("experiment-seeds-huge-range", "experiment {S} --team-sizes 2 --seeds 1-99999999999",
       "--seeds", "more than 10000"),
    _c("experiment-seeds-word", "experiment {S} --team-sizes 2 --seeds all", "--seeds"),
    _c("experiment-seeds-double-comma", "experiment {S} --team-sizes 2 --seeds 1,,2", "--seeds"),
    _c("experiment-focus-maybe", "experiment {S} --team-sizes 2 --seeds 1 --focus maybe",
       "--focus", "maybe"),
    _c("experiment-focus-empty", "experiment {S} --team-sizes 2 --seeds 1 --focus ''",
       "--focus"),
    _c("experiment-strength-2", "experiment {S} --team-sizes 2 --seeds 1 --strength 0.5,2",
       "--strength", "[0, 1]"),
    _c("experiment-strength-nan", "experiment {S} --team-sizes 2 --seeds 1 --strength nan",
       "--strength", "[0, 1]"),
    _c("experiment-time-limit-0", "experiment {S} --team-sizes 2 --seeds 1 --time-limit 0",
       "--time-limit"),
    _c("experiment-time-limit-nan", "experiment {S} --team-sizes 2 --seeds 1 --time-limit nan",
       "time"),
    _c("experiment-time-limit-inf", "experiment {S} --team-sizes 2 --seeds 1 --time-limit inf",
       "time"),
    _c("experiment-workers-0", "experiment {S} --team-sizes 2 --seeds 1 --workers 0",
       "--workers", ">= 1"),
    _c("experiment-workers-huge", "experiment {S} --team-sizes 2 --seeds 1 --workers 100000",
       "--workers", "at most"),
    _c("experiment-workers-word", "experiment {S} --team-sizes 2 --seeds 1 --workers all",
       "--workers", "not an integer"),
    _c("experiment-set-no-name", "experiment {S} --team-sizes 2 --seeds 1 --set =1", "--set",
       "NAME=VALUE"),
    _c("experiment-set-no-value-sign", "experiment {S} --team-sizes 2 --seeds 1 --set items",
       "--set", "NAME=VALUE"),
    _c("experiment-set-unknown", "experiment {S} --team-sizes 2 --seeds 1 --set gravity=1 "
       "--db {T}/x.db", "gravity"),
    _c("experiment-vary-no-values", "experiment {S} --team-sizes 2 --seeds 1 --vary items=",
       "--vary"),
    _c("experiment-vary-unknown", "experiment {S} --team-sizes 2 --seeds 1 --vary wind=1,2 "
       "--db {T}/x.db", "wind"),
    _c("experiment-dask-no-port", "experiment {S} --team-sizes 2 --seeds 1 --dask tcp://host",
       "--dask"),
    _c("experiment-dask-bad-port", "experiment {S} --team-sizes 2 --seeds 1 "
       "--dask tcp://host:99999", "--dask"),
    # experiment: files
    _c("experiment-rules-file", "experiment {R} --team-sizes 2 --seeds 1 --db {T}/x.db",
       "wrong-kind"),
    _c("experiment-missing-scenario", "experiment {T}/missing.yaml --team-sizes 2 --seeds 1 "
       "--db {T}/x.db", "missing.yaml"),
    _c("experiment-dir-scenario", "experiment {DIR} --team-sizes 2 --seeds 1 --db {T}/x.db",
       "adir"),
    _c("experiment-binary-scenario", "experiment {BIN} --team-sizes 2 --seeds 1 --db {T}/x.db",
       "yaml-not-text"),
    _c("experiment-db-dir", "experiment {S} --team-sizes 2 --seeds 1 --time-limit 1 "
       "--workers 1 --quiet --db {DIR}", "adir"),
    _c("experiment-db-parent-file", "experiment {S} --team-sizes 2 --seeds 1 --time-limit 1 "
       "--workers 1 --quiet --db {TXT}/x.sqlite", "x.sqlite"),
    _c("experiment-db-readonly", "experiment {S} --team-sizes 2 --seeds 1 --time-limit 1 "
       "--workers 1 --quiet --db {RO}/x.sqlite", "x.sqlite"),
    _c("experiment-db-binary", "experiment {S} --team-sizes 2 --seeds 1 --time-limit 1 "
       "--workers 1 --quiet --db {BIN}", "binary.bin"),
    _c("experiment-db-fifo", "experiment {S} --team-sizes 2 --seeds 1 --time-limit 1 "
       "--workers 1 --quiet --db {FIFO}", "pipe", "cannot open"),
    _c("experiment-db-dev-null", "experiment {S} --team-sizes 2 --seeds 1 --time-limit 1 "
       "--workers 1 --quiet --db /dev/null", "/dev/null", "cannot open"),
    # export
    _c("export-no-db", "export", "required"),
    _c("export-dev-zero", "export /dev/zero", "no results store"),
    _c("export-missing", "export {T}/missing.sqlite", "no results store"),
    _c("export-dir", "export {DIR}", "no results store"),
    _c("export-text-file", "export {TXT}", "notes.txt"),
    _c("export-binary", "export {BIN}", "binary.bin"),
    _c("export-empty", "export {EMPTY}", "empty"),
    _c("export-o-empty", "export {DB} -o ''", "--output", "empty path"),
    _c("export-o-readonly-root", "export {DB} -o {RO}", "--output", "not writable"),
    _c("export-o-csv-is-a-folder", "export {DB} -o {CSVDIR}", "runs.csv", "Is a directory"),
    # reproduce
    _c("reproduce-missing", "reproduce {T}/missing.yaml -o {T}/r --quiet", "missing.yaml"),
    _c("reproduce-dir", "reproduce {DIR} -o {T}/r --quiet", "adir"),
    _c("reproduce-rules-file", "reproduce {R} -o {T}/r --quiet", "wrong-kind"),
    _c("reproduce-o-file", "reproduce {S} -o {TXT} --quick", "--output", "is a file"),
    _c("reproduce-o-readonly", "reproduce {S} -o {RO}/r --quick", "--output", "not writable"),
    _c("reproduce-o-empty", "reproduce {S} -o '' --quick", "--output", "empty path"),
    _c("reproduce-time-limit-nan", "reproduce {S} -o {T}/r --time-limit nan", "--time-limit"),
    _c("reproduce-time-limit-inf", "reproduce {S} -o {T}/r --time-limit inf", "--time-limit"),
    _c("reproduce-time-limit-0", "reproduce {S} -o {T}/r --time-limit 0", "--time-limit"),
    _c("reproduce-workers-0", "reproduce {S} -o {T}/r --workers 0", "--workers", ">= 1"),
    _c("reproduce-seeds-0", "reproduce {S} -o {T}/r --seeds 0", "--seeds", ">= 1"),
    _c("reproduce-seeds-huge", "reproduce {S} -o {T}/r --seeds 99999999999", "--seeds",
       "more than 10000"),
    _c("reproduce-team-sizes-0", "reproduce {S} -o {T}/r --team-sizes 0", "--team-sizes",
       ">= 1"),
    _c("reproduce-two-scenarios", "reproduce {S} {S} -o {T}/r", "unrecognized arguments"),
    # plot
    _c("plot-no-output", "plot {DB}", "required", "--output"),
    _c("plot-missing", "plot {T}/missing.sqlite -o {T}/figs", "no results store"),
    _c("plot-dir", "plot {DIR} -o {T}/figs", "no results store"),
    _c("plot-text-file", "plot {TXT} -o {T}/figs", "notes.txt"),
    _c("plot-binary", "plot {BIN} -o {T}/figs", "binary.bin"),
    _c("plot-o-empty", "plot {DB} -o ''", "--output", "empty path"),
    _c("plot-o-readonly-root", "plot {DB} -o {RO}", "--output", "not writable"),
    _c("plot-o-figure-is-a-folder", "plot {DB} -o {FIGSDIR}", "fig6.png", "Is a directory"),
    _c("plot-o-unicode-file", "plot {DB} -o {UNI}/fichier.txt", "--output", "is a file"),
    # report
    _c("report-no-db", "report", "required"),
    _c("report-missing", "report {T}/missing.sqlite", "no results store"),
    _c("report-dir", "report {DIR}", "no results store"),
    _c("report-text-file", "report {TXT}", "notes.txt"),
    _c("report-binary", "report {BIN}", "binary.bin"),
    _c("report-fifo", "report {FIFO}", "no results store"),
    _c("report-code-hash-none", "report {DB} --code-hash deadbeef", "deadbeef"),
    _c("report-o-empty", "report {DB} -o ''", "--output", "empty path"),
    _c("report-o-trailing-slash", "report {DB} -o {T}/reports/", "--output", "name a file"),
    _c("report-o-unicode-dir", "report {DB} -o {UNI}", "--output", "is a folder"),
    # robustness
    _c("robustness-no-db", "robustness", "required"),
    _c("robustness-missing", "robustness {T}/missing.sqlite", "no results store"),
    _c("robustness-empty-file", "robustness {EMPTY}", "empty"),
    _c("robustness-foreign-db", "robustness {FOREIGN}", "foreign.sqlite"),
    _c("robustness-no-baseline", "robustness {DB} --baseline nope",
       "no runs of the baseline scenario 'nope'"),
    _c("robustness-code-hash-none", "robustness {DB} --code-hash deadbeef", "deadbeef"),
    _c("robustness-stall-nan", "robustness {DB} --stall nan", "--stall", "finite"),
    _c("robustness-stall-zero", "robustness {DB} --stall 0", "--stall", "> 0"),
    _c("robustness-o-dir", "robustness {DB} -o {DIR}", "--output", "is a folder"),
    _c("robustness-o-readonly", "robustness {DB} -o {RO}/r.md", "--output", "not writable"),
    # store
    _c("store-no-action", "store", "required", "ACTION"),
    _c("store-unknown-action", "store repair {DB}", "invalid choice"),
    _c("store-check-missing", "store check {T}/missing.sqlite", "no results store"),
    _c("store-check-dir", "store check {DIR}", "no results store"),
    _c("store-check-binary", "store check {BIN}", "binary.bin"),
    _c("store-check-text", "store check {TXT}", "notes.txt"),
    _c("store-check-fifo", "store check {FIFO}", "no results store"),
    _c("store-salvage-no-new", "store salvage {DB}", "required"),
    _c("store-salvage-onto-itself", "store salvage {DB} {DB}", "already exists"),
    _c("store-salvage-into-dir", "store salvage {DB} {DIR}", "already exists"),
    _c("store-salvage-readonly", "store salvage {DB} {RO}/new.sqlite", "new.sqlite"),
    _c("store-salvage-parent-file", "store salvage {DB} {TXT}/new.sqlite", "new.sqlite"),
    _c("store-salvage-missing", "store salvage {T}/missing.sqlite {T}/new.sqlite",
       "missing.sqlite"),
]

CASES = ISSUE + OURS


class _Hang(BaseException):
    """Raised by the alarm: a BaseException, so main()'s catch-all cannot hide it."""


@dataclass(frozen=True)
class Places:
    """The paths the table's placeholders stand for."""

    values: dict[str, str]

    def argv(self, case: Case) -> list[str]:
        quoted = {k: shlex.quote(v) for k, v in self.values.items()}
        return shlex.split(case.argv.format(**quoted))


def _readonly_place(tmp: Path) -> str:
    """A folder nothing can be written in, or "" if this machine has none.

    A ``chmod 0o555`` folder is read-only for everyone but root; root ignores
    permission bits, and there ``/sys`` (sysfs refuses new files to root too)
    stands for a read-only filesystem. Either is tried for real before use.
    """
    candidates = [tmp / "readonly"]
    candidates[0].mkdir()
    candidates[0].chmod(0o555)
    candidates.append(Path("/sys"))
    for place in candidates:
        probe = place / "mapfocus-probe"
        try:
            probe.mkdir()
        except OSError:
            return str(place)
        probe.rmdir()
    return ""


@pytest.fixture(scope="module")
def places(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Places]:
    tmp = tmp_path_factory.mktemp("hostile")
    (tmp / "notes.txt").write_text("hello\n", encoding="utf-8")
    (tmp / "adir").mkdir()
    (tmp / "empty.sqlite").write_bytes(b"")
    (tmp / "binary.bin").write_bytes(bytes(range(256)) * 4)
    uni = tmp / "ünï cødé"
    uni.mkdir()
    (uni / "fichier.txt").write_text("x", encoding="utf-8")
    (tmp / "out" / "trace.jsonl").mkdir(parents=True)
    (tmp / "pics" / "arena.png").mkdir(parents=True)
    (tmp / "figs" / "fig6.png").mkdir(parents=True)
    (tmp / "csv" / "runs.csv").mkdir(parents=True)
    (tmp / "btl").mkdir()
    (tmp / "btl" / "btlog").write_text("not a folder", encoding="utf-8")
    (tmp / "badrun").mkdir()
    (tmp / "badrun" / "trace.jsonl").write_text('{"type": "header"}\n{junk\n', encoding="utf-8")
    with sqlite3.connect(tmp / "foreign.sqlite") as con:
        con.execute("CREATE TABLE invoices (id INTEGER PRIMARY KEY, total REAL)")
        con.execute("INSERT INTO invoices (total) VALUES (9.5)")
    con.close()
    fifo = ""
    if hasattr(os, "mkfifo"):
        os.mkfifo(tmp / "pipe")
        fifo = str(tmp / "pipe")
    db = tmp / "store.sqlite"
    code = main(["experiment", str(ROOT / "scenarios" / "foraging.yaml"), "--team-sizes", "2",
                 "--seeds", "1", "--time-limit", "1", "--workers", "1", "--quiet",
                 "--db", str(db)])
    assert code == 0
    yield Places({
        "S": str(ROOT / "scenarios" / "foraging.yaml"), "R": str(ROOT / "rules" / "foraging.yaml"),
        "RF": str(ROOT / "rules" / "focus.yaml"), "B": str(ROOT / "behaviours" / "foraging.yaml"),
        "RECRUIT": str(ROOT / "behaviours" / "recruit.yaml"),
        "T": str(tmp), "TXT": str(tmp / "notes.txt"), "DIR": str(tmp / "adir"),
        "EMPTY": str(tmp / "empty.sqlite"), "BIN": str(tmp / "binary.bin"), "UNI": str(uni),
        "TRACEDIR": str(tmp / "out"), "PICSDIR": str(tmp / "pics"),
        "FIGSDIR": str(tmp / "figs"), "CSVDIR": str(tmp / "csv"), "BTLOGFILE": str(tmp / "btl"),
        "BADRUN": str(tmp / "badrun"),
        "FOREIGN": str(tmp / "foreign.sqlite"), "DB": str(db),
        "RO": _readonly_place(tmp), "FIFO": fifo,
    })
    (tmp / "readonly").chmod(0o755)  # so that pytest can remove it


def run_cli(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    """``main(argv)`` under a 60 s alarm: its exit status and all it printed."""
    def ring(signum: int, frame: FrameType | None) -> None:
        raise _Hang

    old = signal.signal(signal.SIGALRM, ring)
    signal.alarm(ALARM_S)
    try:
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse's usage errors
            code = exc.code if isinstance(exc.code, int) else 2
        except _Hang:
            pytest.fail(f"mapfocus {shlex.join(argv)} ran longer than {ALARM_S} s")
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    captured = capsys.readouterr()
    return code, captured.out + captured.err


@pytest.mark.parametrize("case", [
    pytest.param(c, id=c.id, marks=[pytest.mark.slow] if c.slow else []) for c in CASES])
def test_a_bad_invocation_is_a_named_error(case: Case, places: Places,
                                           capsys: pytest.CaptureFixture[str],
                                           monkeypatch: pytest.MonkeyPatch) -> None:
    if case.needs and not places.values[case.needs]:
        pytest.skip(f"no {case.needs} place on this machine")
    monkeypatch.chdir(places.values["T"])  # a default output (results.sqlite) lands here
    argv = places.argv(case)
    code, output = run_cli(argv, capsys)
    shown = f"mapfocus {shlex.join(argv)} -> exit {code}:\n{output}"
    assert code in (1, 2), shown
    assert "Traceback" not in output, shown
    assert "internal error" not in output, shown
    for expected in case.expect:
        assert expected in output, f"{expected!r} missing: {shown}"


def test_the_table_covers_the_issue_and_every_subcommand() -> None:
    """At least 120 cases of our own beside the issue's; every subcommand
    (``mapfocus --help``) has some; ids are unique."""
    from mapfocus.cli import build_parser

    assert len(OURS) >= 120
    assert len({c.id for c in CASES}) == len(CASES)
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    commands = set(sub.choices or ())
    covered = {c.argv.split()[0] for c in CASES if c.argv}
    assert commands <= covered, commands - covered


def test_the_readonly_place_is_really_read_only(places: Places) -> None:
    """The read-only rows test what they claim (or are skipped, said so)."""
    place = places.values["RO"]
    if not place:
        pytest.skip("no read-only place here (root without /sys)")
    with pytest.raises(OSError):
        (Path(place) / "mapfocus-probe").mkdir()


# -- what the checks must not refuse -----------------------------------------------------------

def test_missing_folders_are_made(places: Places, tmp_path: Path,
                                  capsys: pytest.CaptureFixture[str]) -> None:
    """A parent that can be made is not a mistake: every writing command makes it."""
    graph = tmp_path / "a" / "b" / "g.dot"
    assert run_cli(["graph", places.values["R"], "-o", str(graph)], capsys)[0] == 0
    assert graph.is_file()
    csv = tmp_path / "c" / "d"
    assert run_cli(["export", places.values["DB"], "-o", str(csv)], capsys)[0] == 0
    assert (csv / "runs.csv").is_file()
    schema = tmp_path / "ünï" / "rules.json"
    assert run_cli(["schema", "--out", str(schema)], capsys)[0] == 0
    assert schema.is_file()
    report = tmp_path / "e" / "f" / "report.md"
    assert run_cli(["report", places.values["DB"], "-o", str(report)], capsys)[0] == 0
    assert report.read_text(encoding="utf-8").startswith("# ")


def test_a_run_with_nothing_to_do_keeps_its_trace_without_pictures(
        places: Places, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """No items: the mission is complete before the first step, so there is
    no step to draw; that was exit 1 ("no step records to draw") after the run."""
    code, output = run_cli(["run", places.values["S"], "--items", "0", "--out", str(tmp_path),
                            *TINY.split()], capsys)
    assert code == 0, output
    assert "no pictures: the run took no step" in output
    assert (tmp_path / "trace.jsonl").is_file() and not (tmp_path / "arena.png").exists()


def test_the_checks_leave_nothing_behind(places: Places, tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    """The writability probe is removed, and a refused command writes nothing."""
    run_cli(["report", places.values["DB"], "-o", str(tmp_path)], capsys)
    run_cli(["graph", places.values["R"], "-o", str(tmp_path / "x" / "g.bogus")], capsys)
    leftovers = [p.name for p in tmp_path.rglob("*") if p.name.startswith(".mapfocus")]
    assert leftovers == []
    assert not (tmp_path / "x").exists()  # an unknown suffix makes no folder


def test_a_run_keeps_its_trace_when_the_pictures_fail(
        places: Places, tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    """Drawing fails after the run: the trace and focus.json stay, the
    summary is printed, and the error says where the results are (exit 1)."""
    from mapfocus.viz import arena

    def broken(*args: object, **kwargs: object) -> list[Path]:
        raise OSError(28, "No space left on device", str(tmp_path / "arena.png"))

    monkeypatch.setattr(arena, "write_pictures", broken)
    code, output = run_cli(["run", places.values["S"], "--out", str(tmp_path),
                            *TINY.split()], capsys)
    assert code == 1, output
    assert "trace sha256" in output
    assert "No space left on device" in output and "kept in" in output
    assert (tmp_path / "trace.jsonl").stat().st_size > 0
    assert (tmp_path / "focus.json").is_file()
    assert "internal error" not in output


def test_a_write_that_fails_late_is_one_line(places: Places, tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str],
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    """A path that passed the check can still fail when written (a full
    disk, a race): the file and the reason, exit 1, not an internal error."""
    from mapfocus.viz import graphs

    def full(graph: object, path: object) -> None:
        raise OSError(28, "No space left on device", str(path))

    monkeypatch.setitem(graphs.DATA_WRITERS, ".dot", full)
    code, output = run_cli(["graph", places.values["R"], "-o", str(tmp_path / "g.dot")], capsys)
    assert code == 1, output
    assert f"{tmp_path / 'g.dot'}: No space left on device" in output
    assert "internal error" not in output


def test_an_mp4_without_ffmpeg_is_refused_before_the_run(
        places: Places, tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    """It used to be found after the whole run, when the pictures were drawn."""
    from mapfocus.viz import arena

    monkeypatch.setattr(arena, "_ffmpeg_available", lambda: False)
    code, output = run_cli(["run", places.values["S"], "--out", str(tmp_path / "o"),
                            "--animate", "mp4", *TINY.split()], capsys)
    assert code == 2, output
    assert "--out" in output and "ffmpeg" in output
    assert not (tmp_path / "o" / "trace.jsonl").exists()  # nothing ran


@pytest.mark.parametrize(("argv", "expected"), [
    (["run", "{S}", "--out", "out\0put"], "NUL byte"),
    (["report", "{DB}", "-o", "re\0port.md"], "NUL byte"),
    (["run", "scen\0ario.yaml"], "NUL byte"),
    (["graph", "ru\0les.yaml", "-o", "g.svg"], "NUL byte"),
], ids=["run-out", "report-o", "run-scenario", "graph-file"])
def test_a_path_holding_a_nul_byte_is_named(argv: list[str], expected: str, places: Places,
                                             capsys: pytest.CaptureFixture[str],
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    """No shell passes a NUL byte, but a Python caller of main() can: open()
    raised ValueError, an internal error."""
    monkeypatch.chdir(places.values["T"])
    code, output = run_cli([a.format(**places.values) for a in argv], capsys)
    assert code in (1, 2) and expected in output and "internal error" not in output, output


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no named pipes here")
def test_a_named_pipe_with_a_writer_is_read(tmp_path: Path) -> None:
    """The loader opens pipes without blocking (one nobody writes to was a
    hang), yet still reads a pipe that has a writer."""
    import threading
    import time

    from mapfocus.lang.rules import load_rules

    pipe = tmp_path / "rules.yaml"
    os.mkfifo(pipe)
    text = (ROOT / "rules" / "focus.yaml").read_text(encoding="utf-8")

    def write() -> None:
        with open(pipe, "w", encoding="utf-8") as f:  # blocks until the reader opens
            f.write(text)

    writer = threading.Thread(target=write)
    writer.start()
    time.sleep(0.3)  # the writer waits in open(): it counts as one, so no EOF yet
    try:
        assert stat.S_ISFIFO(os.stat(pipe).st_mode)
        rules = load_rules(str(pipe))
    finally:
        writer.join(timeout=10)
    assert "item" in rules.types.object_types


if __name__ == "__main__":  # pragma: no cover - a quick look at the table
    print(f"{len(ISSUE)} issue cases, {len(OURS)} of ours", file=sys.stderr)
