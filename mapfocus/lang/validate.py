"""``mapfocus validate``: check files and folders, report every problem at once.

Each YAML file under the given paths is loaded with the bounded loader,
its ``version`` and ``kind`` are checked, and it is checked as a document of
its kind (``rules`` and ``behaviours`` by :func:`~mapfocus.lang.rules.check_rules`,
``scenario`` by :func:`~mapfocus.lang.scenario.check_scenario`). The result lists
every diagnostic of every file, sorted by position, de-duplicated (an
imported file is reported once).

A file whose ``# yaml-language-server: $schema=PATH`` comment names a file
that does not exist (a shipped file copied elsewhere keeps its relative
``../schemas/rules.json``) gets a warning, ``schema-comment``, whose hint is
the command that writes the schema there (:func:`check_schema_comment`);
warnings never make a file invalid.

>>> report = validate_paths(["rules"])
>>> report.ok, report.files[:1]
(True, ['rules/focus.yaml'])
"""

from __future__ import annotations

import dataclasses
import os
import re
import urllib.parse
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

from mapfocus.diagnostics import DEFAULT_CAP, Diagnostic, Diagnostics, Mark, did_you_mean
from mapfocus.errors import MapFocusError
from mapfocus.focus.metrics import MetricRegistry
from mapfocus.lang.kinds import FILE_KINDS
from mapfocus.lang.plugins import Plugins, bundle
from mapfocus.lang.rules import check_rules
from mapfocus.lang.scenario import Scenario, check_scenario
from mapfocus.lang.yamlsource import MapNode, Node, load_yaml
from mapfocus.model import layout

__all__ = [
    "ALL_KINDS",
    "YAML_SUFFIXES",
    "UsageError",
    "ValidationReport",
    "check_file",
    "check_schema_comment",
    "format_report",
    "validate_paths",
    "yaml_files",
]

YAML_SUFFIXES = (".yaml", ".yml")
#: Every file kind validate knows.
ALL_KINDS = FILE_KINDS


class UsageError(MapFocusError):
    """A path that does not exist: the caller's mistake, exit status 2."""


@dataclass
class ValidationReport:
    """Files checked and the problems found."""

    files: list[str] = field(default_factory=list)
    diagnostics: list[Diagnostic] = field(default_factory=list)
    dropped: int = 0

    @property
    def errors(self) -> list[Diagnostic]:
        return [d for d in self.diagnostics if d.severity == "error"]

    @property
    def ok(self) -> bool:
        return not self.errors and self.dropped == 0

    def to_json(self) -> dict[str, Any]:
        return {
            "ok": self.ok,
            "files": self.files,
            "errors": len(self.errors),
            "dropped": self.dropped,
            "diagnostics": [d.to_json() for d in self.diagnostics],
        }


def yaml_files(path: str) -> list[str]:
    """YAML files at ``path`` (itself, or below it, sorted; hidden folders skipped).

    The paths are normalised (``./f.yaml`` is ``f.yaml``), as the rule loader
    normalises an import's path: a file checked itself and imported by another
    is then one file, and its problems are reported (and counted) once.

    >>> yaml_files("./rules/../rules/focus.yaml")
    ['rules/focus.yaml']
    """
    if os.path.isfile(path):
        return [os.path.normpath(path)]
    found: list[str] = []
    for root, dirs, names in os.walk(path):
        dirs[:] = sorted(d for d in dirs if not d.startswith("."))
        found.extend(os.path.normpath(os.path.join(root, n))
                     for n in sorted(names) if n.endswith(YAML_SUFFIXES))
    return found


def check_file(path: str, sink: Diagnostics, *, plugins: Plugins | None = None,
               registry: MetricRegistry | None = None) -> None:
    """Check one file as the kind it declares, recording problems in ``sink``.

    Rule and behaviour files load through :func:`~mapfocus.lang.rules.check_rules`,
    which checks the header (version, kind) itself: one parse per file. Only
    a file whose kind the rule loader does not know is read again, to send a
    scenario to :func:`~mapfocus.lang.scenario.check_scenario` or to suggest the
    right kind among all of them. ``plugins`` is what the files may name
    (see :func:`~mapfocus.lang.rules.check_rules`; ``registry=`` is deprecated).
    """
    plugins = bundle(plugins, caller="check_file", registry=registry)
    check_schema_comment(path, sink)
    before = len(sink.items)
    rules = check_rules(path, sink, plugins=plugins)
    for imported in rules.files[1:] if rules is not None else ():
        check_schema_comment(imported, sink)  # reported once (validate_paths de-duplicates)
    for i, d in enumerate(sink.items[before:], start=before):
        if d.code == "unknown-kind" and d.mark.path == path:
            kind = _declared_kind(path)
            if kind == "scenario":
                del sink.items[before:]
                scenario = check_scenario(path, sink, plugins=plugins)
                if scenario is not None:
                    _check_layout(scenario, sink)
                    _check_carriers(scenario, sink)
                return
            if isinstance(kind, str):
                hint = did_you_mean(kind, ALL_KINDS) or "one of: " + ", ".join(ALL_KINDS)
                sink.items[i] = dataclasses.replace(d, hint=hint)
            return


#: The yaml-language-server's modeline: ``# yaml-language-server: $schema=WHERE``.
_MODELINE = re.compile(r"^(\s*#\s*yaml-language-server:\s*\$schema=)(\S+)")
_KIND_LINE = re.compile(r"""^kind:\s*["']?([A-Za-z_]+)""")


def check_schema_comment(path: str, sink: Diagnostics) -> None:
    """Warn (``schema-comment``, at the path in the comment) when the file's
    ``$schema=`` comment names a file, relative to the file's folder or
    absolute (``file://`` too), that does not exist: an editor then checks
    nothing, silently. A URL (``https://...``) is not checked. The hint names
    ``mapfocus schema KIND --out PATH``, which writes the schema where the
    comment looks for it (PATH as seen from where validate runs).

    >>> import tempfile
    >>> folder = tempfile.mkdtemp()
    >>> path = os.path.join(folder, "r.yaml")
    >>> with open(path, "w") as f:
    ...     _ = f.write("# yaml-language-server: $schema=schemas/rules.json\\nkind: rules\\n")
    >>> sink = Diagnostics()
    >>> check_schema_comment(path, sink)
    >>> d = sink.items[0]
    >>> d.severity, d.code, (d.mark.line, d.mark.col), d.hint.split("'")[1].split(" --out")[0]
    ('warning', 'schema-comment', (1, 33), 'mapfocus schema rules')
    """
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            lines = f.read().splitlines()
    except OSError:
        return  # the loader reports a file it cannot read
    found = next(((i, m) for i, line in enumerate(lines)
                  if (m := _MODELINE.match(line)) is not None), None)
    if found is None:
        return
    index, match = found
    written = match.group(2)
    target = written
    if written.startswith("file://"):
        target = urllib.parse.unquote(urllib.parse.urlparse(written).path)
    elif "://" in written:
        return  # a URL: editors fetch it; nothing here can tell whether it is there
    where = os.path.normpath(os.path.join(os.path.dirname(path), target))
    if os.path.isfile(where):
        return
    kinds = [m.group(1) for line in lines if (m := _KIND_LINE.match(line)) is not None]
    stem = os.path.splitext(os.path.basename(target))[0]
    kind = next((k for k in (*kinds, stem) if k in FILE_KINDS), "rules")
    sink.warning(Mark(path, index + 1, len(match.group(1)) + 1), "schema-comment",
                 f"the $schema comment names '{written}', which does not exist from this "
                 "file's folder (editors check nothing)",
                 hint=f"write the schema there with 'mapfocus schema {kind} --out {where}', "
                      "or point the comment at a schema file that exists")


def _check_layout(scenario: layout.LayoutScenario, sink: Diagnostics) -> None:
    """Whether the items and the team can be laid out, by the simulator's own
    seeded draws (:func:`mapfocus.model.layout.check`); a failure is reported
    at the items' count or the team's size (the key that asks for too much)."""
    problem = layout.check(scenario)
    if problem is None:
        return
    node: Node | None = load_yaml(scenario.path, diagnostics=Diagnostics())
    mark = node.mark if node is not None else Mark(scenario.path)
    for key in ("items", "count") if problem.part == "items" else ("team", "size"):
        node = node.get(key) if isinstance(node, MapNode) else None
        mark = node.mark if node is not None else mark
    sink.error(mark, f"{problem.part}-do-not-fit", problem.reason,
               hint="bodies are placed at random, each clear of the walls and of those "
                    "placed before it: ask for fewer or smaller ones, or a larger arena")


def _check_carriers(scenario: Scenario, sink: Diagnostics) -> None:
    """Warn (``team-too-small``) when the team is smaller than the carry rule
    needs: an item moves only with its holder and ``task.supporters`` mates
    beside it, so a smaller team can never deliver one. A warning, not an
    error: such a run still runs (to watch search alone, say)."""
    needed = scenario.task.supporters + 1
    members = scenario.team.members
    team = scenario.team.size if members is None else len(members)
    if team >= needed or scenario.items.count == 0:
        return
    node: Node | None = load_yaml(scenario.path, diagnostics=Diagnostics())
    mark = node.mark if isinstance(node, MapNode) else Mark(scenario.path)
    key_path = "team"
    team_node = node.get("team") if isinstance(node, MapNode) else None
    if isinstance(team_node, MapNode):
        key = "members" if "members" in team_node else "size"
        found = team_node.get(key)
        mark, key_path = (found.mark, f"team.{key}") if found is not None else (
            team_node.mark, "team")
    sink.warning(mark, "team-too-small",
                 f"a team of {team} robot{'s' if team != 1 else ''} can never carry an item: "
                 f"the carry rule needs {needed} (the holder and task.supporters = "
                 f"{scenario.task.supporters})", key_path=key_path,
                 hint=f"make the team at least {needed} robots, or lower task.supporters")


def _declared_kind(path: str) -> object:
    # keep_whole: an ambiguous boolean elsewhere does not hide the kind.
    root = load_yaml(path, diagnostics=Diagnostics(), keep_whole=True)
    kind = root.get("kind") if isinstance(root, MapNode) else None
    return getattr(kind, "value", None)


def validate_paths(paths: Sequence[str | os.PathLike[str]], *, cap: int = DEFAULT_CAP,
                   plugins: Plugins | None = None,
                   registry: MetricRegistry | None = None) -> ValidationReport:
    """Check every YAML file under ``paths`` against ``plugins`` (default: the
    built-ins and the installed plugins; ``registry=`` is deprecated).

    Raises :class:`UsageError` for a path that does not exist. A folder with
    no YAML file in it is an error (``no-yaml-files``): nothing was checked.
    """
    plugins = bundle(plugins, caller="validate_paths", registry=registry)
    sink = Diagnostics(cap=cap)
    report = ValidationReport()
    for raw in paths:
        path = os.fspath(raw)
        if not os.path.exists(path):
            raise UsageError(f"no such file or directory: {path}")
        files = yaml_files(path)
        if not files:
            sink.error(Mark(path), "no-yaml-files", "no .yaml or .yml file found here")
        for f in files:
            if f not in report.files:
                report.files.append(f)
                check_file(f, sink, plugins=plugins)
    report.diagnostics = _unique(sink.sorted())
    report.dropped = sink.dropped
    return report


def _unique(items: Iterable[Diagnostic]) -> list[Diagnostic]:
    seen: set[tuple[Mark, str, str]] = set()
    out = []
    for d in items:
        key = (d.mark, d.code, d.message)
        if key not in seen:
            seen.add(key)
            out.append(d)
    return out


def format_report(report: ValidationReport) -> str:
    """Text output: one line per diagnostic, then a summary line."""
    lines = [d.format() for d in report.diagnostics]
    if report.dropped:
        lines.append(f"... and {report.dropped} more problems not shown")
    n_err = len(report.errors) + report.dropped
    n_files = len(report.files)
    plural = "" if n_files == 1 else "s"
    if n_err:
        lines.append(f"{n_err} error{'s' if n_err != 1 else ''} in {n_files} file{plural}")
    else:
        lines.append(f"{n_files} file{plural} valid")
    return "\n".join(lines)
