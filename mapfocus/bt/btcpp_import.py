"""Import a BehaviorTree.CPP format-4 XML tree as a mapfocus behaviour file.

The tree may use the registered action primitives (by their names, as
``<move_to_nearest type="item" speed="0.4"/>`` or ``<Action ID="...">``) and
the nodes :mod:`mapfocus.bt.btcpp` exports (``MFCondition``, ``MFRetry``,
...); every ``<BehaviorTree ID>`` becomes an HLB of that name, every
``<SubTree ID>`` a reference to it, its attributes the HLB's arguments.
The result is YAML text that ``mapfocus validate`` accepts:

>>> print(import_xml('''<root BTCPP_format="4" main_tree_to_execute="Main">
...   <BehaviorTree ID="Main">
...     <ReactiveFallback name="look">
...       <MFCondition expression="any item where distance &lt; 1"/>
...       <wander name="Wander" speed="0.3"/>
...     </ReactiveFallback>
...   </BehaviorTree>
... </root>''', "t.xml"), end="")
# imported from t.xml by mapfocus import-xml (BehaviorTree.CPP format 4)
version: 1
kind: "behaviours"
llb:
  Wander:
    action: "wander"
    with:
      speed: 0.3
hlb:
  Main:
    tree:
      selector:
        name: "look"
        memory: false
        children:
          - condition: "any item where distance < 1"
          - "Wander"

A named action becomes an LLB of that name, an unnamed one stays inline.

Errors are located (``file:line:col``, the element and its key path), have
their own codes and suggest the node ID meant:

>>> try:
...     import_xml('<root BTCPP_format="4"><BehaviorTree ID="M"><wandr/></BehaviorTree></root>',
...                "t.xml")
... except ConfigError as exc:
...     print(exc.diagnostics[0].format())  # doctest: +NORMALIZE_WHITESPACE
t.xml:1:45: error[btcpp-unknown-node]: unknown node ID 'wandr' (at BehaviorTree[M]/wandr);
    did you mean 'wander'?
"""

from __future__ import annotations

import json
import re
import xml.parsers.expat
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from mapfocus.diagnostics import Diagnostics, Mark, did_you_mean
from mapfocus.errors import ConfigError
from mapfocus.lang.behaviourfiles import TREE_KEYWORDS
from mapfocus.lang.manifests import DEFAULT_ACTIONS, ActionRegistry

__all__ = ["Element", "import_xml", "parse_xml", "yaml_text"]

#: The most elements an imported file may hold (a bound, like the YAML loader's).
MAX_ELEMENTS = 100_000


@dataclass
class Element:
    """An XML element with where it starts (1-based line and column)."""

    tag: str
    attrib: dict[str, str]
    mark: Mark
    children: list[Element] = field(default_factory=list)


def parse_xml(text: str, path: str, sink: Diagnostics) -> Element | None:
    """The element tree of ``text``, each element with its position; a
    malformed document is one located ``btcpp-xml`` error. DTDs (and so
    entity definitions) are refused."""
    parser = xml.parsers.expat.ParserCreate()
    stack: list[Element] = []
    top: list[Element] = []
    count = [0]

    def start(tag: str, attrib: dict[str, str]) -> None:
        count[0] += 1
        if count[0] > MAX_ELEMENTS:
            raise _TooBigError
        el = Element(tag, dict(attrib), Mark(path, parser.CurrentLineNumber,
                                             parser.CurrentColumnNumber + 1))
        (stack[-1].children if stack else top).append(el)
        stack.append(el)

    def end(_tag: str) -> None:
        stack.pop()

    def doctype(*_args: Any) -> None:
        raise _DoctypeError

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.StartDoctypeDeclHandler = doctype
    try:
        parser.Parse(text, True)
    except xml.parsers.expat.ExpatError as exc:
        sink.error(Mark(path, exc.lineno, exc.offset + 1), "btcpp-xml",
                   f"not well-formed XML: {xml.parsers.expat.ErrorString(exc.code)}")
        return None
    except _DoctypeError:
        sink.error(Mark(path, parser.CurrentLineNumber, parser.CurrentColumnNumber + 1),
                   "btcpp-xml", "a DOCTYPE is not allowed in a BehaviorTree.CPP file")
        return None
    except _TooBigError:
        sink.error(Mark(path, parser.CurrentLineNumber, parser.CurrentColumnNumber + 1),
                   "btcpp-too-big", f"more than {MAX_ELEMENTS} elements")
        return None
    return top[0] if top else None


class _DoctypeError(Exception):
    pass


class _TooBigError(Exception):
    pass


# -- what each node ID imports as ------------------------------------------------------

_COMPOSITES = {"Sequence": ("sequence", True), "ReactiveSequence": ("sequence", False),
               "Fallback": ("selector", True), "ReactiveFallback": ("selector", False)}
#: decorator ID -> (kind, port of its parameter, the parameter's type)
_DECORATORS: Mapping[str, tuple[str, str | None, type | None]] = {
    "Inverter": ("inverter", None, None), "ForceSuccess": ("failure_is_success", None, None),
    "ForceFailure": ("success_is_failure", None, None),
    "KeepRunningUntilFailure": ("success_is_running", None, None),
    "MFRetry": ("retry", "attempts", int), "MFRepeat": ("repeat", "times", int),
    "MFTimeout": ("timeout", "seconds", float), "MFOneShot": ("one_shot", None, None),
    "MFFailureIsRunning": ("failure_is_running", None, None),
    "MFRunningIsFailure": ("running_is_failure", None, None),
    "MFRunningIsSuccess": ("running_is_success", None, None),
}
_PARAM_NAMES = {"retry": "attempts", "repeat": "times", "timeout": "seconds"}
#: BT.CPP built-ins whose ticks differ from mapfocus's nearest kind: refused, with it.
_UNSUPPORTED = {
    "Parallel": "MFParallel (BT.CPP's Parallel returns at a threshold before ticking the "
                "later children)",
    "ParallelAll": "MFParallel", "RetryUntilSuccessful": "MFRetry (one failure per tick)",
    "Repeat": "MFRepeat (one success per tick)", "Timeout": "MFTimeout (robot-clock seconds)",
    "RunOnce": "MFOneShot",
}
_ROBOT_ONLY = ("MFDecisionIs", "MFIdle")
_GENERIC = ("Action", "Condition", "Control", "Decorator")
_META = ("name", "_uid", "_fullpath")


@dataclass
class _Importer:
    path: str
    sink: Diagnostics
    actions: ActionRegistry
    trees: dict[str, Element] = field(default_factory=dict)
    calls: dict[str, dict[str, str]] = field(default_factory=dict)  # tree ID -> arg kinds
    llbs: dict[str, dict[str, Any]] = field(default_factory=dict)
    tree: str = ""  # the BehaviorTree being imported
    #: (element, key path, tree, the $params it reads)
    uses: list[tuple[Element, str, str, set[str]]] = field(default_factory=list)
    #: (SubTree element, key path, calling tree, called ID, its arguments)
    sites: list[tuple[Element, str, str, str, set[str]]] = field(default_factory=list)

    def known_ids(self) -> list[str]:
        return [*_COMPOSITES, *_DECORATORS, "MFParallel", "MFCondition", "SubTree",
                *self.actions.names()]

    def error(self, el: Element, code: str, message: str, where: str,
              hint: str | None = None) -> None:
        self.sink.error(el.mark, code, message, hint=hint, key_path=where)

    def node(self, el: Element, where: str) -> Any:
        nid = el.attrib.get("ID", el.tag) if el.tag in _GENERIC else el.tag
        where = f"{where}/{nid}"
        if nid in _COMPOSITES or nid == "MFParallel":
            return self.composite(el, nid, where)
        if nid in _DECORATORS:
            return self.decorator(el, nid, where)
        if nid == "SubTree":
            return self.subtree(el, where)
        if nid == "MFCondition":
            return self.condition(el, where)
        if nid in _UNSUPPORTED:
            self.error(el, "btcpp-unsupported", f"BT.CPP's {nid} has no mapfocus kind that "
                       "ticks the same", where, f"use {_UNSUPPORTED[nid]}")
            return None
        if nid in _ROBOT_ONLY:
            self.error(el, "btcpp-robot-node", f"{nid} is made by the robot compiler (a "
                       "robot's guard or idle branch), not written in a behaviour", where,
                       "import one behaviour's tree: export it with --behaviour NAME")
            return None
        if self.actions.find(nid) is not None:
            return self.action(el, nid, where)
        self.error(el, "btcpp-unknown-node", f"unknown node ID '{nid}'", where,
                   did_you_mean(nid, self.known_ids()))
        return None

    def children(self, el: Element, where: str) -> list[Any] | None:
        built = [self.node(c, f"{where}[{i}]" if len(el.children) > 1 else where)
                 for i, c in enumerate(el.children)]
        return None if any(b is None for b in built) else built

    def composite(self, el: Element, nid: str, where: str) -> Any:
        self.no_ports(el, where, ("policy", "synchronise") if nid == "MFParallel" else ())
        if not el.children:
            self.error(el, "btcpp-children", f"{nid} needs at least one child", where)
            return None
        kids = self.children(el, where)
        if kids is None:
            return None
        body: dict[str, Any] = {}
        if nid == "MFParallel":
            kind = "parallel"
            default = "parallel"
            policy = el.attrib.get("policy", "success_on_all")
            if policy not in ("success_on_all", "success_on_one"):
                self.error(el, "btcpp-port-value", "policy is success_on_all or success_on_one",
                           f"{where}.policy", did_you_mean(policy, ("success_on_all",
                                                                   "success_on_one")))
                return None
            sync = self.boolean(el, "synchronise", where, True)
            if sync is None:
                return None
            body.update(policy=policy, synchronise=sync)
        else:
            kind, memory = _COMPOSITES[nid]
            default = kind
            body["memory"] = memory
        name = el.attrib.get("name")
        head = {"name": name} if name and name != default else {}
        return {kind: {**head, **body, "children": kids}}

    def decorator(self, el: Element, nid: str, where: str) -> Any:
        kind, port, ptype = _DECORATORS[nid]
        self.no_ports(el, where, (port,) if port else ())
        if len(el.children) != 1:
            self.error(el, "btcpp-children", f"{nid} decorates exactly one child, got "
                       f"{len(el.children)}", where)
            return None
        child = self.node(el.children[0], where)
        if child is None:
            return None
        if port is None:
            return {kind: child}
        text = el.attrib.get(port)
        if text is None:
            self.error(el, "btcpp-missing-port", f"{nid} needs port '{port}'", f"{where}.{port}")
            return None
        value = _number(text, ptype)
        if value is None or value <= 0:
            self.error(el, "btcpp-port-value", f"port '{port}' of {nid} is a"
                       f"{'n integer' if ptype is int else ' number'} > 0, got {text!r}",
                       f"{where}.{port}")
            return None
        return {kind: {_PARAM_NAMES[kind]: value, "child": child}}

    def condition(self, el: Element, where: str) -> Any:
        self.no_ports(el, where, ("expression",))
        text = el.attrib.get("expression")
        if text is None:
            self.error(el, "btcpp-missing-port", "MFCondition needs port 'expression'",
                       f"{where}.expression")
            return None
        if el.children:
            self.error(el, "btcpp-children", "a condition has no children", where)
            return None
        self.reads(el, where, text)
        return {"condition": text}

    def reads(self, el: Element, where: str, text: str) -> None:
        """Note the ``$params`` a condition or port reads (checked once every
        tree's parameters are known)."""
        names = set(re.findall(r"\$([A-Za-z_][A-Za-z0-9_]*)", text))
        if names:
            self.uses.append((el, where, self.tree, names))

    def subtree(self, el: Element, where: str) -> Any:
        sid = el.attrib.get("ID")
        if sid is None or sid not in self.trees:
            self.error(el, "btcpp-unknown-subtree", f"no BehaviorTree with ID '{sid}'", where,
                       did_you_mean(str(sid), self.trees))
            return None
        args = {k: v for k, v in el.attrib.items() if k not in (*_META, "ID", "_autoremap")}
        kinds = self.calls.setdefault(sid, {})
        values: dict[str, Any] = {}
        for k, text in args.items():
            value = _literal(text)
            kind = kinds.setdefault(k, _kind_of(value))
            if _kind_of(value) != kind and not (kind == "float" and isinstance(value, int)):
                self.error(el, "btcpp-port-value", f"argument '{k}' of SubTree '{sid}' is "
                           f"{kind} where it is called first, got {text!r}", f"{where}.{k}")
                return None
            values[k] = value
        self.sites.append((el, where, self.tree, sid, set(args)))
        return {sid: values} if values else sid

    def action(self, el: Element, nid: str, where: str) -> Any:
        params = self.actions.spec(nid) or {}
        out: dict[str, Any] = {"action": nid}
        name = el.attrib.get("name")
        if name and name != nid:
            out["name"] = name
        with_: dict[str, Any] = {}
        for key, text in el.attrib.items():
            if key in _META or (key == "ID" and el.tag in _GENERIC):
                continue
            param = params.get(key)
            if param is None:
                self.error(el, "btcpp-unknown-port", f"action '{nid}' has no port '{key}'",
                           f"{where}.{key}", did_you_mean(key, params) or
                           (f"its ports: {', '.join(params)}" if params else "it has none"))
                return None
            value = self.port_value(el, key, text, param.kind, where)
            if value is _BAD:
                return None
            if isinstance(value, str):
                self.reads(el, f"{where}.{key}", value)
            with_[key] = value
        if el.children:
            self.error(el, "btcpp-children", f"action '{nid}' has no children", where)
            return None
        if with_:
            out["with"] = with_
        return self.as_llb(out)

    def as_llb(self, inline: dict[str, Any]) -> Any:
        """A named action becomes an LLB of that name (what an LLB is: a named
        action with its arguments), referred to by name; the same name with
        other arguments, or a name that cannot be an LLB's, stays inline."""
        name = inline.get("name")
        if not isinstance(name, str) or not _PLAIN_KEY.fullmatch(name) or \
                name in TREE_KEYWORDS or name in self.trees or \
                "$" in json.dumps(inline.get("with", {})):  # reads the HLB's $params
            return inline
        body = {k: v for k, v in inline.items() if k != "name"}
        if self.llbs.setdefault(name, body) != body:
            return inline
        return name

    def port_value(self, el: Element, key: str, text: str, kind: str, where: str) -> Any:
        ref = re.fullmatch(r"\{([A-Za-z_][A-Za-z0-9_]*)\}", text)
        if ref:  # a BT.CPP blackboard port: the HLB's parameter of that name
            return f"${ref.group(1)}"
        if kind == "bool":
            if text in ("true", "false"):
                return text == "true"
        elif kind in ("float", "int"):
            value = _number(text, float if kind == "float" else int)
            if value is not None:
                return value
        elif kind in ("strs", "attributes", "metrics", "fields"):
            try:
                return json.loads(text)
            except ValueError:
                pass
        else:
            return text
        self.error(el, "btcpp-port-value", f"port '{key}' is {kind}, got {text!r}",
                   f"{where}.{key}")
        return _BAD

    def boolean(self, el: Element, key: str, where: str, default: bool) -> bool | None:
        text = el.attrib.get(key)
        if text is None:
            return default
        if text in ("true", "false"):
            return text == "true"
        self.error(el, "btcpp-port-value", f"port '{key}' is true or false, got {text!r}",
                   f"{where}.{key}")
        return None

    def no_ports(self, el: Element, where: str, allowed: Sequence[str]) -> None:
        for key in el.attrib:
            if key in _META or key in allowed or (key == "ID" and el.tag in _GENERIC):
                continue
            self.error(el, "btcpp-unknown-port", f"{el.tag} has no port '{key}'",
                       f"{where}.{key}", did_you_mean(key, allowed) or
                       (f"its ports: {', '.join(allowed)}" if allowed else "it has none"))


_BAD: Any = object()


def _number(text: str, kind: type | None) -> Any:
    try:
        value = int(text) if kind is int else float(text)
    except ValueError:
        return None
    return value if kind is int or (value == value and abs(value) != float("inf")) else None


def _literal(text: str) -> Any:
    """A SubTree argument's value: a bool, number or string, as its text says."""
    if text in ("true", "false"):
        return text == "true"
    for kind in (int, float):
        value = _number(text, kind)
        if value is not None:
            return value
    return text


def _kind_of(value: Any) -> str:
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int):
        return "int"
    return "float" if isinstance(value, float) else "str"


def import_xml(text: str, path: str = "<xml>", *, imports: Sequence[str] = (),
               actions: ActionRegistry = DEFAULT_ACTIONS) -> str:
    """The behaviour file (YAML text) of a BT.CPP format-4 document.

    Every ``<BehaviorTree>`` becomes an HLB (the main tree first), ``imports``
    the file's ``imports:`` (for the protocols its actions name). Raises
    :class:`~mapfocus.errors.ConfigError` with every problem found, located.
    """
    sink = Diagnostics()
    root = parse_xml(text, path, sink)
    if root is None:
        if not sink.has_errors:
            sink.error(Mark(path), "btcpp-xml", "an empty document")
        raise ConfigError(sink.sorted())
    imp = _Importer(path, sink, actions)
    order = _check_root(root, imp)
    declared = _subtree_models(root)
    hlbs: dict[str, Any] = {}
    for tree_id in order:
        el = imp.trees[tree_id]
        where = f"BehaviorTree[{tree_id}]"
        if len(el.children) != 1:
            imp.error(el, "btcpp-children", f"BehaviorTree '{tree_id}' has exactly one root "
                      f"node, got {len(el.children)}", where)
            continue
        imp.tree = tree_id
        tree = imp.node(el.children[0], where)
        if tree is not None:
            hlbs[tree_id] = tree
    if not sink.has_errors:
        _check_calls(imp, declared)
    if sink.has_errors:
        raise ConfigError(sink.sorted())
    return yaml_text(_document(path, hlbs, imp.calls, declared, imp.llbs, imports))


def _check_calls(imp: _Importer, declared: Mapping[str, Mapping[str, dict[str, Any]]]
                 ) -> None:
    """What only the whole document shows: a ``$param`` no call of its tree
    gives, a SubTree call lacking an argument that others give, a subtree
    that calls itself."""
    params = {tid: set(imp.calls.get(tid, {})) | set(declared.get(tid, {})) for tid in imp.trees}
    for el, where, tid, names in imp.uses:
        for name in sorted(names - params.get(tid, set())):
            imp.error(el, "btcpp-unknown-param", f"'${name}' is no parameter of BehaviorTree "
                      f"'{tid}'", where, (did_you_mean(name, params[tid]) or
                                          f"its parameters: {', '.join(sorted(params[tid]))}")
                      if params.get(tid) else f"give the SubTree calls of '{tid}' an "
                      f"attribute '{name}', or declare it in the TreeNodesModel")
    for el, where, _caller, sid, args in imp.sites:
        defaults = {k for k, d in declared.get(sid, {}).items() if "default" in d}
        for name in sorted(params[sid] - args - defaults):
            imp.error(el, "btcpp-subtree-args", f"SubTree '{sid}' needs argument '{name}' "
                      "(other calls give it, and the TreeNodesModel gives no default)",
                      f"{where}.{name}")
    calls: dict[str, list[tuple[Element, str, str]]] = {}
    for el, where, caller, sid, _args in imp.sites:
        calls.setdefault(caller, []).append((el, where, sid))
    done: set[str] = set()  # trees whose calls are all explored (each tree once)

    def visit(tid: str, stack: tuple[str, ...]) -> None:
        for el, where, sid in calls.get(tid, []):
            if sid in stack:
                chain = " -> ".join([*stack[stack.index(sid):], sid])
                imp.error(el, "btcpp-subtree-cycle", f"subtree cycle: {chain}", where)
            elif sid not in done:
                visit(sid, (*stack, sid))
        done.add(tid)

    for tid in imp.trees:
        if tid not in done:
            visit(tid, (tid,))


#: BT.CPP port type -> behaviour parameter kind.
_KINDS = {"bool": "bool", "int": "int", "double": "float", "float": "float"}


def _subtree_models(root: Element) -> dict[str, dict[str, dict[str, Any]]]:
    """The SubTree ports the TreeNodesModel declares: ID -> name -> {kind, default}."""
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for model in (c for c in root.children if c.tag == "TreeNodesModel"):
        for st in (c for c in model.children if c.tag == "SubTree"):
            ports = out.setdefault(st.attrib.get("ID", ""), {})
            for port in st.children:
                name = port.attrib.get("name")
                if not name:
                    continue
                decl: dict[str, Any] = {"kind": _KINDS.get(port.attrib.get("type", ""), "str")}
                if "default" in port.attrib:
                    value = _literal(port.attrib["default"])
                    decl["default"] = value if _kind_of(value) == decl["kind"] or (
                        decl["kind"] == "float" and isinstance(value, int)) else \
                        port.attrib["default"]
                ports[name] = decl
    return out


def _check_root(root: Element, imp: _Importer) -> list[str]:
    """The BehaviorTree IDs, the main tree first; checks the root element."""
    if root.tag != "root":
        imp.error(root, "btcpp-root", f"the document element is <root>, got <{root.tag}>", "root")
        return []
    fmt = root.attrib.get("BTCPP_format")
    if fmt != "4":
        imp.error(root, "btcpp-format", f"BTCPP_format=\"4\" is required, got {fmt!r}",
                  "root.BTCPP_format", "mapfocus reads BehaviorTree.CPP 4 XML only")
    for el in root.children:
        if el.tag == "BehaviorTree":
            tid = el.attrib.get("ID")
            if not tid:
                imp.error(el, "btcpp-tree-id", "a BehaviorTree needs an ID", "BehaviorTree")
            elif tid in TREE_KEYWORDS:
                imp.error(el, "btcpp-tree-id", f"'{tid}' is a keyword of mapfocus's tree "
                          "language: it cannot name an HLB", f"BehaviorTree[{tid}]",
                          f"rename the tree, e.g. '{tid}-tree'")
            elif tid in imp.trees:
                imp.error(el, "btcpp-duplicate-tree", f"a second BehaviorTree '{tid}'",
                          f"BehaviorTree[{tid}]")
            else:
                imp.trees[tid] = el
        elif el.tag not in ("TreeNodesModel", "include"):
            imp.error(el, "btcpp-root-child", f"unexpected <{el.tag}> in <root>", "root",
                      did_you_mean(el.tag, ("BehaviorTree", "TreeNodesModel")))
    main = root.attrib.get("main_tree_to_execute")
    if main is not None and main not in imp.trees:
        imp.error(root, "btcpp-unknown-subtree", f"main_tree_to_execute names no BehaviorTree "
                  f"'{main}'", "root.main_tree_to_execute", did_you_mean(main, imp.trees))
        return []
    if not imp.trees and not imp.sink.has_errors:
        imp.error(root, "btcpp-no-tree", "the document has no BehaviorTree", "root")
    ids = list(imp.trees)
    return ([main] + [i for i in ids if i != main]) if main else ids


def _document(path: str, hlbs: Mapping[str, Any], calls: Mapping[str, Mapping[str, str]],
              declared: Mapping[str, Mapping[str, dict[str, Any]]],
              llbs: Mapping[str, Any], imports: Sequence[str]) -> dict[str, Any]:
    doc: dict[str, Any] = {"#": f"imported from {path} by mapfocus import-xml "
                                "(BehaviorTree.CPP format 4)",
                           "version": 1, "kind": "behaviours"}
    if imports:
        doc["imports"] = list(imports)
    if llbs:
        doc["llb"] = dict(llbs)
    body: dict[str, Any] = {}
    for tid, tree in hlbs.items():
        entry: dict[str, Any] = {}
        params = {k: {"kind": kind} for k, kind in calls.get(tid, {}).items()}
        params.update(declared.get(tid, {}))  # the model's kinds and defaults win
        if params:
            entry["params"] = params
        entry["tree"] = tree
        body[tid] = entry
    doc["hlb"] = body
    return doc


# -- a small YAML writer ---------------------------------------------------------------

_PLAIN_KEY = re.compile(r"[A-Za-z_][A-Za-z0-9_-]*")
_YAML_WORDS = {"true", "false", "null", "yes", "no", "on", "off", "y", "n", "~"}


def yaml_text(doc: Mapping[str, Any]) -> str:
    """Block-style YAML of plain data (dicts, lists, strings, numbers, bools);
    a top-level ``"#"`` key is written as a comment. Strings are always
    double-quoted (JSON escapes are YAML's), so no value is misread.

    >>> print(yaml_text({"#": "hi", "a": {"b c": [1, "x", {"d": True}]}, "e": []}), end="")
    # hi
    a:
      "b c":
        - 1
        - "x"
        - d: true
    e: []
    """
    lines: list[str] = []
    for key, value in doc.items():
        if key == "#":
            lines.append(f"# {value}")
        else:
            lines += _entry(key, value, "")
    return "\n".join(lines) + "\n"


def _key(key: str) -> str:
    return key if _PLAIN_KEY.fullmatch(key) and key.lower() not in _YAML_WORDS \
        else json.dumps(key, ensure_ascii=False)


def _scalar(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, Mapping) and not value:
        return "{}"
    if isinstance(value, list) and not value:
        return "[]"
    return json.dumps(str(value), ensure_ascii=False)


def _entry(key: str, value: Any, pad: str) -> list[str]:
    if isinstance(value, Mapping) and value:
        return [f"{pad}{_key(key)}:", *_mapping(value, pad + "  ")]
    if isinstance(value, list) and value:
        return [f"{pad}{_key(key)}:", *_items(value, pad + "  ")]
    return [f"{pad}{_key(key)}: {_scalar(value)}"]


def _mapping(value: Mapping[str, Any], pad: str) -> list[str]:
    return [line for k, v in value.items() for line in _entry(k, v, pad)]


def _items(values: list[Any], pad: str) -> Iterator[str]:
    for v in values:
        if isinstance(v, Mapping) and v:
            body = _mapping(v, pad + "  ")
            yield pad + "- " + body[0][len(pad) + 2:]
            yield from body[1:]
        elif isinstance(v, list) and v:
            body = list(_items(v, pad + "  "))
            yield pad + "- " + body[0][len(pad) + 2:]
            yield from body[1:]
        else:
            yield f"{pad}- {_scalar(v)}"
