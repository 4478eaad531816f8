"""The Groot2 monitor protocol of BehaviorTree.CPP 4, spoken by mapfocus.

Groot2 (BT.CPP's editor and monitor) watches a running tree through the
executor's ``Groot2Publisher``: a ZeroMQ REP socket on a port, and a PUB
socket on the next port. This module is that server for a mapfocus tree,
byte for byte as BT.CPP 4.8's ``groot2_protocol.h`` and
``groot2_publisher.cpp`` (the version behaviortreepy 0.1.4 ships), and a
small client for the terminal team view and the tests. It is the only
module that imports ``zmq`` (the ``monitor`` extra).

The wire format
    Every request and reply is a multipart ZeroMQ message. A request's first
    part is 6 bytes: protocol id (uint8, always 2), request type (one ASCII
    character, :class:`RequestType`), a unique id (uint32, little-endian) the
    client picks. A reply's first part is 22 bytes: the same 6 (with the
    protocol id set to 2, the type and unique id echoed) and the tree's
    16-byte UUID (version-4 layout), fixed for the server's life. A refused
    request gets the two parts ``b"error"`` and a message instead.

==================  ======  ================================================================
request             type    reply after the header
==================  ======  ================================================================
FULLTREE            ``T``   the tree as BT.CPP XML with a ``_uid`` on every node
STATUS              ``S``   the status buffer: per node, uid (uint16 LE) + status (uint8)
BLACKBOARD          ``B``   (2nd part: ``;``-separated tree names) MessagePack of
                            ``{tree: {key: value}}`` (nil when nothing matched)
HOOKS_DUMP          ``D``   ``[]`` (JSON: mapfocus installs no hooks)
REMOVE_ALL_HOOKS    ``A``   nothing (there are none); DISABLE_ALL_HOOKS ``X`` likewise
HOOK_INSERT         ``I``   refused: ``error`` (breakpoints would change the run)
HOOK_REMOVE         ``R``   refused as BT.CPP does for an unknown hook: ``Node ID not found``
BREAKPOINT_UNLOCK   ``U``   likewise
TOGGLE_RECORDING    ``r``   (2nd part ``start``/``stop``) ``start``: the wall clock in
                            microseconds since the epoch, as text; ``stop``: nothing
GET_TRANSITIONS     ``t``   the transitions since the last call (at most 1000), 9 bytes
                            each: microseconds since ``start`` (6 bytes LE), uid, status
anything else               ``error`` / ``Request not recognized``
==================  ======  ================================================================

A first part that is not 6 bytes gets ``error`` / ``wrong request header``;
a request needing a second part without one gets ``must be 2 parts message``
(BT.CPP's texts). The PUB socket is bound as BT.CPP binds it (Groot2
subscribes to it for breakpoint notices) and never sends: mapfocus has no
breakpoints.

Statuses
    BT.CPP's ``NodeStatus``: IDLE 0, RUNNING 1, SUCCESS 2, FAILURE 3,
    SKIPPED 4. A node that *became* IDLE is shown in the status buffer as
    10 + the status it left (12: idle after SUCCESS), which Groot2 draws
    faded; .btlog files and recorded transitions carry the plain status.
    :data:`STATUS_CODES` maps py_trees' statuses (the one table):

>>> from py_trees.common import Status
>>> {s.name: STATUS_CODES[s] for s in Status}
{'SUCCESS': 2, 'FAILURE': 3, 'RUNNING': 1, 'INVALID': 0}
>>> encode_request_header(RequestType.STATUS, 0x01020304).hex()
'025304030201'
>>> decode_request_header(bytes.fromhex('025304030201'))
RequestHeader(protocol=2, type=83, unique_id=16909060)
>>> buffer_code(IDLE, previous=SUCCESS, shown=SUCCESS), buffer_code(RUNNING, SUCCESS, 12)
(12, 1)
>>> encode_msgpack({"ROOT": {"decision": "GET-ITEM", "n": 3}}).hex()
'81a4524f4f5482a86465636973696f6ea84745542d4954454da16e03'
"""

from __future__ import annotations

import dataclasses
import enum
import hashlib
import json
import math
import struct
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

from py_trees.behaviour import Behaviour
from py_trees.common import Status

from mapfocus.bt.status import BTCPP_CODES, BTCPP_NAMES
from mapfocus.errors import MapFocusError
from mapfocus.extras import require

require("monitor", "zmq")
import zmq  # noqa: E402  (after require: a missing extra is one line, not a traceback)

__all__ = [
    "DEFAULT_PORT",
    "FAILURE",
    "IDLE",
    "IDLE_FROM",
    "MAX_TRANSITIONS",
    "PROTOCOL_ID",
    "REPLY_HEADER_SIZE",
    "REQUEST_HEADER_SIZE",
    "RUNNING",
    "SKIPPED",
    "STATUS_CODES",
    "STATUS_NAMES",
    "SUCCESS",
    "Groot2Client",
    "Groot2Server",
    "MonitorError",
    "ReplyHeader",
    "RequestHeader",
    "RequestType",
    "StatusTracker",
    "buffer_code",
    "decode_reply_header",
    "decode_request_header",
    "decode_status",
    "decode_transitions",
    "encode_msgpack",
    "encode_reply_header",
    "encode_request_header",
    "encode_status",
    "encode_transitions",
    "new_context",
    "tree_uuid",
]

#: ``kProtocolID`` of groot2_protocol.h.
PROTOCOL_ID = 2
#: Groot2's default port (BT.CPP's ``Groot2Publisher(tree, 1667)``).
DEFAULT_PORT = 1667
REQUEST_HEADER_SIZE = 6
REPLY_HEADER_SIZE = 22
#: BT.CPP keeps at most this many recorded transitions between two GET_TRANSITIONS.
MAX_TRANSITIONS = 1000

# BT.CPP's NodeStatus values.
IDLE, RUNNING, SUCCESS, FAILURE, SKIPPED = 0, 1, 2, 3, 4
#: The status buffer shows a node that became IDLE as IDLE_FROM + what it left.
IDLE_FROM = 10
STATUS_NAMES = BTCPP_NAMES
#: py_trees -> BT.CPP: :data:`mapfocus.bt.status.BTCPP_CODES`, the one table.
STATUS_CODES = BTCPP_CODES


class RequestType(enum.IntEnum):
    """The request types of ``groot2_protocol.h`` (one ASCII character each)."""

    FULLTREE = ord("T")
    STATUS = ord("S")
    BLACKBOARD = ord("B")
    HOOK_INSERT = ord("I")
    HOOK_REMOVE = ord("R")
    BREAKPOINT_REACHED = ord("N")
    BREAKPOINT_UNLOCK = ord("U")
    HOOKS_DUMP = ord("D")
    REMOVE_ALL_HOOKS = ord("A")
    DISABLE_ALL_HOOKS = ord("X")
    TOGGLE_RECORDING = ord("r")
    GET_TRANSITIONS = ord("t")


class MonitorError(MapFocusError):
    """A monitor that cannot start (a port in use, a bad address) or a
    server that does not answer; the message says which and what to do."""


# -- headers ------------------------------------------------------------------------------
_REQUEST = struct.Struct("<BBI")  # protocol, type, unique id (memcpy on a little-endian host)


@dataclasses.dataclass(frozen=True)
class RequestHeader:
    """The 6 bytes that start every request (and reply)."""

    protocol: int
    type: int
    unique_id: int


@dataclasses.dataclass(frozen=True)
class ReplyHeader:
    """The 22 bytes that start every reply: the request's header and the tree's UUID."""

    request: RequestHeader
    tree_id: bytes


def encode_request_header(type: int, unique_id: int, protocol: int = PROTOCOL_ID) -> bytes:
    """``SerializeHeader(RequestHeader)``: protocol, type, unique id."""
    return _REQUEST.pack(protocol, type, unique_id)


def decode_request_header(data: bytes) -> RequestHeader:
    """``DeserializeRequestHeader``; ``data`` must be 6 bytes (the server checks)."""
    protocol, type_, unique_id = _REQUEST.unpack_from(data)
    return RequestHeader(protocol, type_, unique_id)


def encode_reply_header(request: RequestHeader, tree_id: bytes) -> bytes:
    """The reply's header: the request's, with protocol 2, then the tree's UUID."""
    return encode_request_header(request.type, request.unique_id) + tree_id


def decode_reply_header(data: bytes) -> ReplyHeader:
    """``DeserializeReplyHeader``."""
    if len(data) != REPLY_HEADER_SIZE:
        raise MonitorError(f"a Groot2 reply header is {REPLY_HEADER_SIZE} bytes, not "
                           f"{len(data)}")
    return ReplyHeader(decode_request_header(data[:REQUEST_HEADER_SIZE]), bytes(data[6:]))


def tree_uuid(*parts: str) -> bytes:
    """A 16-byte tree id laid out as BT.CPP's ``CreateRandomUUID`` (version 4,
    variant 10), made from ``parts`` (the XML, the robot) rather than drawn:
    the same tree gets the same id in every run, another tree another id
    (Groot2 reloads the tree when the id changes).

    >>> u = tree_uuid("<root/>", "r0")
    >>> len(u), u[6] >> 4, u[8] >> 6, u == tree_uuid("<root/>", "r1")
    (16, 4, 2, False)
    """
    raw = bytearray(hashlib.sha256("\0".join(parts).encode()).digest()[:16])
    raw[8] = (raw[8] & 0xBF) | 0x80
    raw[6] = (raw[6] & 0x4F) | 0x40
    return bytes(raw)


# -- statuses -----------------------------------------------------------------------------
def buffer_code(status: int, previous: int, shown: int) -> int:
    """What the status buffer shows for a node now at ``status`` (BT.CPP's
    code) that was at ``previous`` and shown as ``shown``: BT.CPP's
    ``Groot2Publisher::callback`` writes 10 + the old status when a node
    becomes IDLE, and nothing while it stays so."""
    if status != IDLE:
        return status
    if previous != IDLE:
        return IDLE_FROM + previous
    return shown


def encode_status(entries: Iterable[tuple[int, int]]) -> bytes:
    """A status buffer: uid (uint16 LE) and status code (uint8) per node.

    >>> encode_status([(1, RUNNING), (2, 12)]).hex()
    '01000102000c'
    """
    return b"".join(struct.pack("<HB", uid, code) for uid, code in entries)


def decode_status(data: bytes) -> list[tuple[int, int]]:
    """The (uid, code) pairs of a status buffer.

    >>> decode_status(bytes.fromhex('01000102000c'))
    [(1, 1), (2, 12)]
    """
    if len(data) % 3:
        raise MonitorError(f"a status buffer is 3 bytes per node; got {len(data)} bytes")
    return [struct.unpack_from("<HB", data, i) for i in range(0, len(data), 3)]


def encode_transitions(transitions: Iterable[tuple[int, int, int]]) -> bytes:
    """(microseconds, uid, status) records, 9 bytes each as BT.CPP writes
    them (the low 6 bytes of the time, then uid and status): the body of
    GET_TRANSITIONS and of a .btlog file.

    >>> encode_transitions([(11491, 1, RUNNING)]).hex()
    'e32c00000000010001'
    """
    return b"".join((us & 0xFFFFFFFFFFFF).to_bytes(6, "little") + struct.pack("<HB", uid, st)
                    for us, uid, st in transitions)


def decode_transitions(data: bytes) -> list[tuple[int, int, int]]:
    """The records of :func:`encode_transitions`."""
    if len(data) % 9:
        raise MonitorError(f"transitions are 9 bytes each; got {len(data)} bytes")
    return [(int.from_bytes(data[i:i + 6], "little"), *struct.unpack_from("<HB", data, i + 6))
            for i in range(0, len(data), 9)]


class StatusTracker:
    """A py_trees tree's statuses in BT.CPP's terms, read after every tick.

    ``nodes`` are (uid, behaviour) pairs in the status buffer's order (the
    XML's, :func:`mapfocus.bt.btcpp.tree_xml_with_uids`); one behaviour may
    stand for two uids (a BT.CPP SubTree node and the root it wraps share a
    status). :meth:`update` reads them all, keeps the status buffer
    (:attr:`buffer`) and returns the transitions since the last update, as
    (uid, BT.CPP status): what a .btlog records and Groot2 records.

    >>> import py_trees
    >>> a = py_trees.behaviours.Success("a")
    >>> root = py_trees.composites.Sequence("s", memory=False, children=[a])
    >>> tracker = StatusTracker([(1, root), (2, a)])
    >>> tracker.buffer.hex(), tracker.update()
    ('010000020000', [])
    >>> root.tick_once(); tracker.update(), tracker.buffer.hex()
    ([(1, 2), (2, 2)], '010002020002')
    >>> root.stop(Status.INVALID); tracker.update(), tracker.buffer.hex()
    ([(1, 0), (2, 0)], '01000c02000c')
    """

    __slots__ = ("_buf", "_codes", "_nodes", "_seen", "_uids", "buffer")

    def __init__(self, nodes: Sequence[tuple[int, Behaviour]]) -> None:
        self._uids = [uid for uid, _ in nodes]
        self._nodes = [node for _, node in nodes]
        self._codes = [IDLE] * len(nodes)
        # The py_trees status each node had at the last update: most do not
        # change from tick to tick, and an identity test is cheaper than the
        # enum's hash a table lookup costs.
        self._seen: list[Status] = [Status.INVALID] * len(nodes)
        self._buf = bytearray(encode_status((uid, IDLE) for uid in self._uids))
        #: The status buffer now (an immutable copy: safe to hand to another thread).
        self.buffer = bytes(self._buf)

    @property
    def uids(self) -> list[int]:
        return list(self._uids)

    def statuses(self) -> dict[int, int]:
        """Each uid's BT.CPP status as of the last update."""
        return dict(zip(self._uids, self._codes, strict=True))

    def update(self) -> list[tuple[int, int]]:
        """Read every node; the (uid, status) transitions since the last update."""
        changed: list[tuple[int, int]] = []
        codes, buf, seen = self._codes, self._buf, self._seen
        for i, node in enumerate(self._nodes):
            status = node.status
            if status is seen[i]:
                continue
            seen[i] = status
            code = STATUS_CODES[status]
            previous = codes[i]
            codes[i] = code
            changed.append((self._uids[i], code))
            at = 3 * i + 2
            buf[at] = buffer_code(code, previous, buf[at])
        if changed:
            self.buffer = bytes(buf)
        return changed


# -- MessagePack (the BLACKBOARD reply) ---------------------------------------------------
def encode_msgpack(value: Any) -> bytes:
    """``nlohmann::json::to_msgpack`` of a JSON value (None, bool, int,
    float, str, list, dict); anything else is sent as its ``str``. As
    nlohmann writes them: the smallest integer form, a float as float32
    when that is exact, object keys sorted (a ``std::map``).

    >>> encode_msgpack({"y": 0.1, "x": 0.5}).hex()
    '82a178ca3f000000a179cb3fb999999999999a'
    """
    out = bytearray()
    _pack(value, out)
    return bytes(out)


def _pack(v: Any, out: bytearray) -> None:
    if v is None:
        out += b"\xc0"
    elif v is True or v is False:
        out += b"\xc3" if v else b"\xc2"
    elif isinstance(v, int):
        _pack_int(v, out)
    elif isinstance(v, float):
        # nlohmann's compact floats: float32 when it holds the value exactly
        if _FLOAT32_MAX >= v >= -_FLOAT32_MAX and struct.unpack(">f", struct.pack(">f", v))[0] == v:
            out += b"\xca" + struct.pack(">f", v)
        else:
            out += b"\xcb" + struct.pack(">d", v)
    elif isinstance(v, str):
        data = v.encode()
        n = len(data)
        if n < 32:
            out.append(0xA0 | n)
        elif n < 256:
            out += b"\xd9" + bytes([n])
        else:
            out += b"\xda" + struct.pack(">H", n) if n < 65536 else b"\xdb" + struct.pack(">I", n)
        out += data
    elif isinstance(v, list | tuple):
        out += _container_head(len(v), 0x90, b"\xdc", b"\xdd")
        for x in v:
            _pack(x, out)
    elif isinstance(v, Mapping):
        out += _container_head(len(v), 0x80, b"\xde", b"\xdf")
        for k, x in sorted((str(k), x) for k, x in v.items()):  # a std::map: sorted keys
            _pack(k, out)
            _pack(x, out)
    else:
        _pack(str(v), out)


_FLOAT32_MAX = 3.4028234663852886e38


def _container_head(n: int, fix: int, head16: bytes, head32: bytes) -> bytes:
    if n < 16:
        return bytes([fix | n])
    return head16 + struct.pack(">H", n) if n < 65536 else head32 + struct.pack(">I", n)


def _pack_int(v: int, out: bytearray) -> None:
    # nlohmann's choice: the smallest form, unsigned for non-negative values.
    if 0 <= v < 128:
        out.append(v)
    elif -32 <= v < 0:
        out += struct.pack(">b", v)
    elif v >= 0:
        for fmt, head, top in ((">B", 0xCC, 1 << 8), (">H", 0xCD, 1 << 16),
                               (">I", 0xCE, 1 << 32), (">Q", 0xCF, 1 << 64)):
            if v < top:
                out += bytes([head]) + struct.pack(fmt, v)
                return
        _pack(str(v), out)
    else:
        for fmt, head, low in ((">b", 0xD0, -(1 << 7)), (">h", 0xD1, -(1 << 15)),
                               (">i", 0xD2, -(1 << 31)), (">q", 0xD3, -(1 << 63))):
            if v >= low:
                out += bytes([head]) + struct.pack(fmt, v)
                return
        _pack(str(v), out)


def _json_value(v: Any) -> Any:
    """A blackboard value as BT.CPP's JSON exporter gives it (its ``Any``
    keeps a bool as an integer: ``true`` is exported as 1)."""
    if isinstance(v, bool):
        return int(v)
    if v is None or isinstance(v, int | str):
        return v
    if isinstance(v, float):
        return v if math.isfinite(v) else str(v)
    if isinstance(v, list | tuple):
        return [_json_value(x) for x in v]
    return str(v)


# -- the server ---------------------------------------------------------------------------
def new_context() -> zmq.Context[Any]:
    """A ZeroMQ context for many servers or clients (one I/O thread for all):
    pass it as their ``context`` and ``term()`` it after closing them."""
    return zmq.Context()


@dataclasses.dataclass(frozen=True)
class _Snapshot:
    """What one request reads: published whole by the simulation thread."""

    status: bytes
    board: Mapping[str, Any] | None


class Groot2Server:
    """One tree's Groot2 server: REP on ``port``, PUB on ``port + 1``, on ``host``.

    The simulation thread calls :meth:`publish` after each tick with the
    tracker's status buffer (an immutable ``bytes``) and transitions; the
    server thread answers from the last snapshot published, a single object
    swapped in one assignment, so a reply never mixes two ticks.
    ``board_name`` is the tree name BLACKBOARD requests use for the
    robot's blackboard (published with :meth:`publish`).

    >>> server = Groot2Server("<root/>", 0)   # port 0: nothing is bound until start()
    >>> server.address
    'tcp://127.0.0.1:0'
    """

    def __init__(self, xml: str, port: int, *, host: str = "127.0.0.1",
                 tree_id: bytes | None = None, board_name: str = "",
                 initial_status: bytes = b"", context: zmq.Context[Any] | None = None) -> None:
        self.xml, self.port, self.host = xml, port, host
        self.tree_id = tree_id if tree_id is not None else tree_uuid(xml, str(port))
        self.board_name = board_name
        self._snapshot = _Snapshot(initial_status, None)
        self._own_context = context is None
        self._context = context
        self._rep: zmq.Socket[bytes] | None = None
        self._pub: zmq.Socket[bytes] | None = None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._lock = threading.Lock()  # the recording state and its transitions
        self._recording = False
        self._record_start_us = 0
        self._transitions: deque[tuple[int, int, int]] = deque(maxlen=MAX_TRANSITIONS)
        #: How many requests were answered (replies and refusals), counted as sent.
        self.served = 0

    @property
    def address(self) -> str:
        return f"tcp://{_host_for_url(self.host)}:{self.port}"

    def start(self) -> Groot2Server:
        """Bind both sockets (:class:`MonitorError` if a port is in use or the
        address is bad) and start answering in a thread of its own."""
        if self._context is None:
            self._context = zmq.Context()
        rep = self._socket(zmq.REP)
        pub = self._socket(zmq.PUB)
        try:
            for sock, port in ((rep, self.port), (pub, self.port + 1)):
                sock.bind(f"tcp://{_host_for_url(self.host)}:{port}")
        except zmq.ZMQError as exc:
            rep.close(0)
            pub.close(0)
            self._end_context()
            raise MonitorError(_bind_error(self.host, port, exc)) from None
        self._rep, self._pub = rep, pub
        self._thread = threading.Thread(target=self._serve, name=f"groot2-{self.port}",
                                        daemon=True)
        self._thread.start()
        return self

    def _socket(self, kind: int) -> zmq.Socket[bytes]:
        assert self._context is not None
        sock: zmq.Socket[bytes] = self._context.socket(kind)
        # BT.CPP's options: no linger, 100 ms receive timeout, 1 s send timeout.
        sock.setsockopt(zmq.LINGER, 0)
        sock.setsockopt(zmq.RCVTIMEO, 100)
        sock.setsockopt(zmq.SNDTIMEO, 1000)
        if ":" in self.host:  # an IPv6 address: ZeroMQ listens on IPv4 only unless told
            sock.setsockopt(zmq.IPV6, 1)
        return sock

    def publish(self, status: bytes, transitions: Sequence[tuple[int, int]] = (),
                board: Mapping[str, Any] | None = None) -> None:
        """Make ``status`` (and ``board``, the robot's blackboard) what the
        next requests see; note ``transitions`` if Groot2 is recording."""
        self._snapshot = _Snapshot(status, board)
        if transitions and self._recording:
            now = time.time_ns() // 1000
            with self._lock:
                us = now - self._record_start_us
                self._transitions.extend((us, uid, st) for uid, st in transitions)

    def close(self) -> None:
        """Stop answering, close the sockets (idempotent)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None
        for sock in (self._rep, self._pub):
            if sock is not None:
                sock.close(0)
        self._rep = self._pub = None
        self._end_context()

    def _end_context(self) -> None:
        if self._own_context and self._context is not None:
            self._context.term()
            self._context = None

    def __enter__(self) -> Groot2Server:
        return self.start() if self._rep is None else self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- the server thread -----------------------------------------------------------------
    def _serve(self) -> None:
        sock = self._rep
        assert sock is not None
        while not self._stop.is_set():
            if not sock.poll(100):
                continue
            parts = sock.recv_multipart()
            try:
                reply = self.reply(parts)
            except Exception as exc:  # as BT.CPP: any failure is an error reply
                reply = [b"error", str(exc).encode()]
            self.served += 1
            try:
                sock.send_multipart(reply)
            except zmq.ZMQError:
                break

    def reply(self, parts: Sequence[bytes]) -> list[bytes]:
        """The reply to one request (what the server thread sends)."""
        if len(parts[0]) != REQUEST_HEADER_SIZE:
            return _error("wrong request header")
        request = decode_request_header(parts[0])
        head = encode_reply_header(request, self.tree_id)
        handler = _HANDLERS.get(request.type)
        if handler is None:
            return _error("Request not recognized")
        if handler[1] and len(parts) != 2:
            return _error("must be 2 parts message")
        body = handler[0](self, parts)
        if isinstance(body, _Refusal):
            return _error(body.message)
        return [head] if body is None else [head, body]

    def _full_tree(self, parts: Sequence[bytes]) -> bytes:
        return self.xml.encode()

    def _status(self, parts: Sequence[bytes]) -> bytes:
        return self._snapshot.status

    def _blackboard(self, parts: Sequence[bytes]) -> bytes:
        board = self._snapshot.board
        found: dict[str, Any] = {}
        for name in parts[1].decode(errors="replace").split(";"):
            if name == self.board_name:
                found[name] = {k: _json_value(v) for k, v in (board or {}).items()} or None
        return encode_msgpack(found or None)

    def _hooks_dump(self, parts: Sequence[bytes]) -> bytes:
        return b"[]"

    def _nothing(self, parts: Sequence[bytes]) -> None:
        return None

    def _hook_insert(self, parts: Sequence[bytes]) -> _Refusal:
        json.loads(parts[1])  # a malformed hook is refused for that first, as BT.CPP
        return _Refusal("mapfocus does not support breakpoints or hooks: they would change "
                        "the simulated run")

    def _unknown_hook(self, parts: Sequence[bytes]) -> _Refusal:
        json.loads(parts[1])
        return _Refusal("Node ID not found")

    def _toggle_recording(self, parts: Sequence[bytes]) -> bytes | None:
        command = parts[1]
        with self._lock:
            if command == b"start":
                self._record_start_us = time.time_ns() // 1000
                self._transitions.clear()
                self._recording = True
                return str(self._record_start_us).encode()
            if command == b"stop":
                self._recording = False
        return None

    def _get_transitions(self, parts: Sequence[bytes]) -> bytes:
        with self._lock:
            records = list(self._transitions)
            self._transitions.clear()
        return encode_transitions(records)


@dataclasses.dataclass(frozen=True)
class _Refusal:
    message: str


def _error(message: str) -> list[bytes]:
    return [b"error", message.encode()]


_Handler = Callable[[Groot2Server, Sequence[bytes]], "bytes | _Refusal | None"]
#: request type -> (handler, needs a second part).
_HANDLERS: dict[int, tuple[_Handler, bool]] = {
    RequestType.FULLTREE: (Groot2Server._full_tree, False),
    RequestType.STATUS: (Groot2Server._status, False),
    RequestType.BLACKBOARD: (Groot2Server._blackboard, True),
    RequestType.HOOK_INSERT: (Groot2Server._hook_insert, True),
    RequestType.HOOK_REMOVE: (Groot2Server._unknown_hook, True),
    RequestType.BREAKPOINT_UNLOCK: (Groot2Server._unknown_hook, True),
    RequestType.REMOVE_ALL_HOOKS: (Groot2Server._nothing, False),
    RequestType.DISABLE_ALL_HOOKS: (Groot2Server._nothing, False),
    RequestType.HOOKS_DUMP: (Groot2Server._hooks_dump, False),
    RequestType.TOGGLE_RECORDING: (Groot2Server._toggle_recording, True),
    RequestType.GET_TRANSITIONS: (Groot2Server._get_transitions, False),
}


def _host_for_url(host: str) -> str:
    """ZeroMQ wants IPv6 literals in brackets; ``*`` is every interface."""
    return f"[{host}]" if ":" in host and not host.startswith("[") else host


def _bind_error(host: str, port: int, exc: zmq.ZMQError) -> str:
    if exc.errno == zmq.EADDRINUSE:
        return (f"port {port} on {host} is in use (another monitor, or another program): "
                f"choose another base port with --monitor BASE")
    return f"cannot listen on {host}:{port}: {exc.strerror} (check --bind)"


# -- the client ---------------------------------------------------------------------------
class Groot2Client:
    """A Groot2-protocol client of one server (the terminal view, the tests).

    Each request waits ``timeout`` seconds at most; a server that does not
    answer raises :class:`MonitorError` (the socket is then made anew: a
    ZeroMQ REQ socket that missed a reply cannot send again).
    """

    def __init__(self, host: str, port: int, *, timeout: float = 2.0,
                 context: zmq.Context[Any] | None = None) -> None:
        self.host, self.port, self.timeout = host, port, timeout
        self._own_context = context is None
        self._context = context or zmq.Context()
        self._sock: zmq.Socket[bytes] | None = None
        self._next_id = 1
        #: The header of the last reply (its tree id tells a new tree from the old).
        self.last_header = ReplyHeader(RequestHeader(PROTOCOL_ID, 0, 0), bytes(16))

    @property
    def address(self) -> str:
        return f"tcp://{_host_for_url(self.host)}:{self.port}"

    def request(self, type: int, *extra: bytes) -> list[bytes]:
        """Send one request; the reply's parts after the header (which is
        decoded into :attr:`last_header`). An ``error`` reply raises MonitorError."""
        parts = self.raw(encode_request_header(type, self._next_id), *extra)
        self._next_id = (self._next_id + 1) & 0xFFFFFFFF
        if parts[0] == b"error":
            raise MonitorError(f"{self.address}: the server refused the request: "
                               f"{b' '.join(parts[1:]).decode(errors='replace')}")
        self.last_header = decode_reply_header(parts[0])
        return parts[1:]

    def raw(self, *parts: bytes) -> list[bytes]:
        """Send ``parts`` as they are; the reply's parts as they came."""
        if self._sock is None:
            self._sock = self._context.socket(zmq.REQ)
            self._sock.setsockopt(zmq.LINGER, 0)
            if ":" in self.host:
                self._sock.setsockopt(zmq.IPV6, 1)
            self._sock.connect(self.address)
        self._sock.send_multipart(list(parts))
        if not self._sock.poll(int(self.timeout * 1000)):
            self._sock.close(0)
            self._sock = None
            raise MonitorError(f"no Groot2 server answers at {self.address} (is "
                               f"'mapfocus run --monitor' running?)")
        return self._sock.recv_multipart()

    def tree_xml(self) -> str:
        return self.request(RequestType.FULLTREE)[0].decode()

    def status(self) -> list[tuple[int, int]]:
        return decode_status(self.request(RequestType.STATUS)[0])

    def close(self) -> None:
        if self._sock is not None:
            self._sock.close(0)
            self._sock = None
        if self._own_context:
            self._context.term()

    def __enter__(self) -> Groot2Client:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
