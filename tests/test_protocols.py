"""The shipped recruitment protocol, written in YAML (behaviours/recruit.yaml) and run
by mapfocus.robot.protocols, against the Python reference it replaced
(mapfocus.testing.handshake):

* differential: teams of callers and volunteers on the scripted backend's lossy,
  reordering, duplicating radio, one team on the reference machines and one on the
  YAML machines, in lockstep from the same seed: every message the same, sent at the
  same time, and every machine in the same state, at every step;
* the safety property of the handshake, for the YAML machines: a call never gets two
  committed supporters (hypothesis over seeds, team sizes and radio faults);
* the package keeps no message of the protocol in code: no runtime module names one,
  and the foraging example runs to the same trace with the reference unimportable.
"""

from __future__ import annotations

import ast
import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_protocol import T, Team, assert_declared, confirms_per_call, make_team

import mapfocus
from mapfocus.lang.protocolspec import ProtocolDef
from mapfocus.lang.rules import load_rules, package_messages
from mapfocus.model.messages import Message
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import Point
from mapfocus.model.worldobject import WorldObject
from mapfocus.robot.protocols import ProtocolSession, RoleMachine
from mapfocus.sim.kinematic import RadioModel
from mapfocus.testing.handshake import CallerState, Timing, VolunteerState

ROOT = Path(__file__).resolve().parents[1]
RECRUIT_FILE = ROOT / "behaviours" / "recruit.yaml"
RULES = load_rules(RECRUIT_FILE)
RECRUIT: ProtocolDef = RULES.behaviours.protocols["recruit"]
KINDS = {n: d.kind for n, d in RULES.variables.items()}
#: The foraging trace of `mapfocus run scenarios/foraging.yaml --robots 4 --seed 1`.
FORAGING_SHA = "335de51a43352a924568d6bad7e70eaa43494d4b4d9c82069b18c4e4b0dbe6f7"


def params(t: Timing) -> dict[str, float]:
    return {k: getattr(t, k) for k in ("answer_window", "call_timeout", "confirm_timeout",
                                       "mate_lost", "heartbeat", "recall_delay")}


class _Me:
    """What the protocol's expressions read of a robot in these tests: a state
    set before each input (the item held, where it is), and its variables."""

    def __init__(self, robot_id: str) -> None:
        self.now = RobotState(robot_id)
        self.vars: dict[str, Any] = {}

    @property
    def state(self) -> RobotState:
        return self.now

    def objects(self, type_name: str) -> Sequence[WorldObject]:
        return ()

    def param(self, name: str) -> Any:
        return None

    def variable(self, name: str) -> Any:
        return self.vars.get(name)

    def message(self, name: str) -> Any:
        return None


def _session(robot_id: str, timing: Timing) -> tuple[ProtocolSession, _Me]:
    me = _Me(robot_id)
    s = ProtocolSession(RECRUIT, robot_id, params=params(timing), view=me, variables=me.vars,
                        variable_kinds=KINDS)
    for name, decl in RULES.variables.items():
        me.vars[name] = decl.default
    return s, me


class _YamlRole:
    """One role of the YAML protocol, for a robot of the reference team."""

    role = ""

    def __init__(self, robot_id: str, timing: Timing = T) -> None:
        self.robot_id, self.timing = robot_id, timing
        session, self.me = _session(robot_id, timing)
        self.m: RoleMachine = session.roles[self.role]

    def on_message(self, msg: Message, now: float) -> None:
        self.m.on_message(msg, now)

    def poll(self, now: float) -> list[Message]:
        return self.m.poll(now)


class YamlCaller(_YamlRole):
    """The YAML protocol's caller role behind the reference Caller's interface."""

    role = "caller"

    @property
    def state(self) -> CallerState:
        return CallerState(self.m.state_name)

    @property
    def mate(self) -> str | None:
        return self.m.peer if self.m.state_name == "confirmed" else None

    @property
    def partner(self) -> str | None:
        return self.m.partner

    @property
    def call_id(self) -> str | None:
        return self.m.conversation

    @property
    def supported(self) -> bool:
        return self.m.state_name == "confirmed" and bool(self.me.vars.get("declared"))

    def call(self, now: float, *, concerns: str | None = None,
             position: tuple[float, float] | None = None) -> Message:
        x, y = position or (0.0, 0.0)
        self.me.now = RobotState(self.robot_id, Point(x, y), held_item=concerns)
        fired, out = self.m.deliver("call", now)
        assert fired and len(out) == 1
        return out[0]

    def finish(self, now: float) -> list[Message]:
        return self.m.deliver("finish", now)[1]


class YamlVolunteer(_YamlRole):
    """The YAML protocol's volunteer role behind the reference Volunteer's
    interface (``consider`` then ``answer``: one input, with the offer)."""

    role = "volunteer"

    def __init__(self, robot_id: str, timing: Timing = T) -> None:
        super().__init__(robot_id, timing)
        self._considered: Message | None = None

    @property
    def state(self) -> VolunteerState:
        return VolunteerState(self.m.state_name)

    @property
    def call_id(self) -> str | None:
        return self.m.conversation

    @property
    def leader(self) -> str | None:
        return self.m.peer

    @property
    def partner(self) -> str | None:
        return self.m.partner

    def open_calls(self, now: float) -> list[Message]:
        return self.m.open_offers(now)

    def consider(self, call: Message, now: float) -> bool:
        if call.kind != "help_call" or call.sender == self.robot_id or self.m.peer is not None:
            return False
        if call not in self.m.open_offers(now):
            return False
        self._considered = call
        return True

    def answer(self, now: float, yes: bool, utility: float = 0.0) -> Message:
        assert self._considered is not None
        offer, self._considered = self._considered, None
        fired, out = self.m.deliver("accept" if yes else "decline", now, offer,
                                    {"bid": float(utility)})
        assert fired and len(out) == 1
        return out[0]

    def quit(self, now: float) -> list[Message]:
        return self.m.deliver("quit", now)[1]


def _plain(value: Any) -> Any:
    """A field as the reference writes it: a point as its (x, y)."""
    if isinstance(value, tuple) and len(value) in (2, 3):
        return (float(value[0]), float(value[1]))
    return value


def said(team: Team, start: int = 0) -> list[tuple[float, str, str, str | None, Any]]:
    return [(t, m.kind, m.sender, m.addressee, sorted((k, _plain(v)) for k, v in
                                                    m.fields.items()))
            for t, m in team.sent[start:]]


def states(team: Team) -> list[tuple[str, str, str | None]]:
    out = [(r, c.state.value, c.partner) for r, c in sorted(team.callers.items())]
    out += [(r, v.state.value, v.partner) for r, v in sorted(team.volunteers.items())]
    return out


def lockstep(seed: int, n: int, radio: RadioModel, steps: int) -> int:
    """Run the reference team and the YAML team side by side; they must agree
    at every step. Returns the number of messages compared."""
    ref = make_team(seed, n, radio)
    yml = make_team(seed, n, radio, caller=YamlCaller,  # type: ignore[arg-type]
                    volunteer=YamlVolunteer)  # type: ignore[arg-type]
    for step in range(steps):
        before = len(ref.sent)
        ref.step()
        yml.step()
        assert said(yml, before) == said(ref, before), f"messages differ at step {step}"
        assert states(yml) == states(ref), f"states differ at step {step}"
    return len(ref.sent)


@pytest.mark.parametrize("radio", [
    RadioModel(),
    RadioModel(loss=0.3, reorder=True, jitter_ticks=2, duplicate=0.2),
    RadioModel(loss=0.6, duplicate=0.4),
    RadioModel(reorder=True, jitter_ticks=3, duplicate=0.5),
], ids=["reliable", "lossy-reordering", "very-lossy", "reordering-duplicating"])
@pytest.mark.parametrize("seed", [1, 7])
def test_the_yaml_protocol_says_what_the_reference_says(seed: int, radio: RadioModel) -> None:
    assert lockstep(seed, 9, radio, 900) > 300


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(2, 10), loss=st.floats(0.0, 0.6),
       reorder=st.booleans(), jitter=st.integers(0, 3), duplicate=st.floats(0.0, 0.5))
def test_the_yaml_protocol_agrees_with_the_reference_under_any_radio(
        seed: int, n: int, loss: float, reorder: bool, jitter: int, duplicate: float) -> None:
    lockstep(seed, n, RadioModel(loss=loss, reorder=reorder, jitter_ticks=jitter,
                                 duplicate=duplicate), 300)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(2, 12), loss=st.floats(0.0, 0.6),
       reorder=st.booleans(), jitter=st.integers(0, 3), duplicate=st.floats(0.0, 0.5))
def test_no_call_of_the_yaml_protocol_gets_two_committed_supporters(
        seed: int, n: int, loss: float, reorder: bool, jitter: int, duplicate: float) -> None:
    radio = RadioModel(loss=loss, reorder=reorder, jitter_ticks=jitter, duplicate=duplicate)
    team = make_team(seed, n, radio, caller=YamlCaller,  # type: ignore[arg-type]
                     volunteer=YamlVolunteer)  # type: ignore[arg-type]
    for _ in range(600):
        team.step()  # Team._check: at most one robot committed to any call, every step
    assert all(k == 1 for k in confirms_per_call(team).values())
    assert_declared(team.sent)


def test_the_property_is_not_vacuous() -> None:
    """The YAML team does form partnerships (and breaks some) on a bad radio."""
    team = make_team(5, 9, RadioModel(loss=0.3, reorder=True, duplicate=0.2),
                     caller=YamlCaller, volunteer=YamlVolunteer)  # type: ignore[arg-type]
    for _ in range(1200):
        team.step()
    kinds = {m.kind for _, m in team.sent}
    assert kinds == set(package_messages().message_types)  # every message was used
    assert len(confirms_per_call(team)) >= 5 and team.partnered_steps > 100


# -- the protocol lives in YAML ------------------------------------------------------------
PACKAGE = Path(mapfocus.__file__).parent


def _string_literals(path: Path) -> set[str]:
    """Every string constant of a module (f-string parts included)."""
    tree = ast.parse(path.read_text("utf-8"))
    return {node.value for node in ast.walk(tree)
            if isinstance(node, ast.Constant) and isinstance(node.value, str)}


def test_no_runtime_module_names_a_message_of_the_protocol() -> None:
    """The package's code (all but the reference in mapfocus.testing) holds no
    message kind of the shipped protocol as a string: they are the YAML's."""
    kinds = set(package_messages().message_types)
    assert kinds >= {"help_call", "confirm", "heartbeat"}
    offenders = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE)
        if rel.parts[0] == "testing":
            continue
        named = _string_literals(path) & kinds
        if named:
            offenders[str(rel)] = sorted(named)
    assert offenders == {}


def test_the_reference_names_the_declared_kinds() -> None:
    from mapfocus.testing import handshake

    written = {handshake.CALL, handshake.ACCEPT, handshake.REFUSE, handshake.CONFIRM,
               handshake.DISMISS, handshake.RELEASE, handshake.HEARTBEAT}
    assert written == set(package_messages().message_types)


def test_an_import_contract_keeps_the_reference_out_of_the_runtime() -> None:
    text = (ROOT / "pyproject.toml").read_text("utf-8")
    assert '"mapfocus.testing.handshake"' in text


@pytest.mark.slow
def test_foraging_runs_to_the_same_trace_without_the_reference(
        early_run: Callable[[str], tuple[int, str, str]]) -> None:
    """The foraging example, with mapfocus.testing.handshake unimportable (the run
    is started as the suite begins, tests/conftest.py): the same trace."""
    code, out, err = early_run("foraging-without-reference")
    assert code == 0, err[-2000:]
    result = json.loads(out)
    assert result["trace_sha256"] == FORAGING_SHA
    assert result["delivered"] == 10 and result["violations"] == 0


_WAITS_FOR_PING = """version: 1
kind: behaviours
messages:
  ping: {fields: {c: id}}
protocols:
  P:
    conversation: c
    roles:
      a:
        initial: s
        states:
          s:
            transitions:
              - {message: ping, conversation: any}
llb:
%s
"""


def test_a_message_a_tree_sends_is_not_never_sent(tmp_path: Path) -> None:
    """protocol-never-sent counts the behaviours' send actions too (no false alarm)."""
    from mapfocus.diagnostics import Diagnostics
    from mapfocus.lang.rules import check_rules

    codes = {}
    sends = "  Ping: {action: send, with: {message: ping, fields: {c: \"'x'\"}}}"
    for name, llb in (("sent", sends), ("unsent", "  Stop: {action: stop}")):
        path = tmp_path / f"{name}.yaml"
        path.write_text(_WAITS_FOR_PING % llb)
        sink = Diagnostics()
        check_rules(path, sink)
        codes[name] = [d.code for d in sink.items]
    assert codes == {"sent": [], "unsent": ["protocol-never-sent"]}


def test_a_protocol_role_is_drawn_as_an_automaton(tmp_path: Path) -> None:
    from helpers import run_cli

    from mapfocus.viz.graphs import protocol_graph

    g = protocol_graph(RECRUIT, "volunteer")
    assert g.graph["initial"] == "free" and set(g.nodes) == {"free", "waiting", "committed"}
    assert ("waiting", "committed") in g.edges()
    # the role's `any: input quit` is listed where no own transition shadows it
    assert "input quit -> free" in g.nodes["committed"]["behaviours"]
    for out in ("v.png", "v.dot"):
        done = run_cli("graph", str(RECRUIT_FILE), "--protocol", "recruit:volunteer",
                       "-o", str(tmp_path / out), cwd=ROOT)
        assert done.returncode == 0, done.stderr
    assert "committed" in (tmp_path / "v.dot").read_text()
    bad = run_cli("graph", str(RECRUIT_FILE), "--protocol", "recruit:leader", "-o",
                  str(tmp_path / "x.png"), cwd=ROOT)
    assert bad.returncode == 1 and "unknown-role" in bad.stderr and "Traceback" not in bad.stderr
