"""The replay page's HTTP server: the page, its JSON endpoints, live events.

A stdlib :class:`~http.server.ThreadingHTTPServer`, bound to 127.0.0.1
unless told otherwise, serving one :class:`~mapfocus.viz.replay.data.RunData`:

``/``                          the page (``static/index.html``, ``app.js``, ``style.css``:
                               shipped in the package, nothing fetched from elsewhere)
``/api/run``                   header, step count, time range, live/done, summary
``/api/frames?start=I&stop=J`` the step records I to J-1 (as in ``trace.jsonl``)
``/api/at?t=T``                the step in force at time T and its index
``/api/decisions?start=I``     the decision records from the I-th on
``/api/state?robot=R&t=T``     robot R's world model, focused map and tree at T
``/api/events?from=I&decisions=J`` live: server-sent events, ``steps`` (the step
                               records from the I-th on and the decision records from
                               the J-th on, batched as they come) then ``end``

Every answer is JSON (``application/json``), a bad query a 400 with
``{"error": ...}``, an unknown path a 404: the page never gets a half answer.
A request naming another host than the server's (``Host:``) is a 403: a
page of another site cannot read the run by renaming itself to 127.0.0.1.

>>> from mapfocus.viz.replay.data import RunData
>>> server = ReplayServer(RunData.empty(), port=0)
>>> server.url.startswith("http://127.0.0.1:")
True
>>> server.close()
"""

from __future__ import annotations

import errno
import json
import math
import socket
import threading
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Any
from urllib.parse import parse_qs, urlsplit

from mapfocus.viz.replay.data import ReplayError, RunData

__all__ = ["STATIC_FILES", "ReplayServer"]

#: The page's files (``static/``) and their content types: nothing else is served.
STATIC_FILES = {"index.html": "text/html; charset=utf-8",
                "app.js": "text/javascript; charset=utf-8",
                "style.css": "text/css; charset=utf-8"}
#: Seconds between two batches of a live event stream (and its keep-alive).
EVENT_BATCH_S = 0.1
KEEPALIVE_S = 5.0


class ReplayServer:
    """Serve ``run`` on ``host:port`` (``port`` 0: any free port; see
    :attr:`url`). A port in use or an address that cannot be bound is a
    :class:`~mapfocus.viz.replay.data.ReplayError`, one line."""

    def __init__(self, run: RunData, *, host: str = "127.0.0.1", port: int = 8765) -> None:
        self.run = run
        bind = "" if host == "*" else host
        try:
            self.httpd = _Server((bind, port), _Handler)
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                raise ReplayError(f"port {port} on {host} is in use: choose another with "
                                  f"--port N") from None
            if isinstance(exc, socket.gaierror) or exc.errno in (errno.EADDRNOTAVAIL,
                                                                 errno.EACCES):
                raise ReplayError(f"cannot listen on {host}:{port}: "
                                  f"{exc.strerror or exc}") from None
            raise ReplayError(f"cannot listen on {host}:{port}: {exc}") from None
        self.httpd.run = run
        # A page of another site that renames itself to 127.0.0.1 (DNS
        # rebinding) sends its own name as Host: only these are answered.
        self.httpd.hosts = None if host in ("*", "", "0.0.0.0", "::") else \
            {"127.0.0.1", "localhost", "[::1]", host}
        self.host = host
        self._thread: threading.Thread | None = None

    @property
    def port(self) -> int:
        """The port listened on (the one chosen when asked for 0)."""
        return int(self.httpd.server_address[1])

    @property
    def url(self) -> str:
        """The page's address (``127.0.0.1`` for a server bound to every interface)."""
        host = "127.0.0.1" if self.host in ("*", "", "0.0.0.0") else self.host
        return f"http://{host}:{self.port}/"

    def serve_forever(self) -> None:
        """Serve in this thread until :meth:`close` (or Ctrl-C)."""
        self.httpd.serve_forever(poll_interval=0.1)

    def start(self) -> ReplayServer:
        """Serve in a background thread (the live run's)."""
        self._thread = threading.Thread(target=self.serve_forever, name="mapfocus-replay",
                                        daemon=True)
        self._thread.start()
        return self

    def close(self) -> None:
        """Stop serving and release the port; open event streams end."""
        self.httpd.closing = True
        with self.run.changed:
            self.run.changed.notify_all()
        if self._thread is not None:
            self.httpd.shutdown()
            self._thread.join(timeout=5)
            self._thread = None
        self.httpd.server_close()


class _Server(ThreadingHTTPServer):
    daemon_threads = True  # an open event stream never holds the process
    allow_reuse_address = False  # a port in use is refused, not shared
    run: RunData
    hosts: set[str] | None = None  # None: any (bound to every interface)
    closing = False


class _BadQueryError(ValueError):
    pass


class _Handler(BaseHTTPRequestHandler):
    server: _Server
    protocol_version = "HTTP/1.1"

    def log_message(self, format: str, *args: Any) -> None:
        pass  # the terminal shows the URL, not every request

    def do_GET(self) -> None:
        parts = urlsplit(self.path)
        query = parse_qs(parts.query)
        path = parts.path
        hosts = self.server.hosts
        if hosts is not None and (self.headers.get("Host") or "").rsplit(":", 1)[0] not in hosts:
            self._json({"error": "this page answers to 127.0.0.1 and localhost only"},
                       HTTPStatus.FORBIDDEN)
            return
        try:
            if path in ("/", "/index.html"):
                self._static("index.html")
            elif path.startswith("/static/") and path[8:] in STATIC_FILES:
                self._static(path[8:])
            elif path == "/api/events":
                self._events(_int(query, "from", 0), _int(query, "decisions", 0))
            elif path.startswith("/api/") and path[5:] in _API:
                self._json(_API[path[5:]](self.server.run, query))
            else:
                self._json({"error": f"no such page: {path}"}, HTTPStatus.NOT_FOUND)
        except _BadQueryError as exc:
            self._json({"error": str(exc)}, HTTPStatus.BAD_REQUEST)
        except (BrokenPipeError, ConnectionResetError):
            pass  # the page went away mid-answer

    def _send(self, body: bytes, content_type: str, status: HTTPStatus = HTTPStatus.OK) -> None:
        self.send_response(status)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(body)

    def _static(self, name: str) -> None:
        body = resources.files("mapfocus.viz.replay").joinpath("static", name).read_bytes()
        self._send(body, STATIC_FILES[name])

    def _json(self, value: Any, status: HTTPStatus = HTTPStatus.OK) -> None:
        self._send(json.dumps(value, separators=(",", ":")).encode(), "application/json",
                   status)

    def _events(self, start: int, decisions: int) -> None:
        """Server-sent events: batches of the steps and decisions since the
        last batch, then ``end`` once the run is done (and the stream closes)."""
        run = self.server.run
        self.send_response(HTTPStatus.OK)
        self.send_header("Content-Type", "text/event-stream")
        self.send_header("Cache-Control", "no-store")
        self.send_header("Connection", "close")
        self.end_headers()
        self.close_connection = True
        sent, decided, idle = max(0, start), max(0, decisions), 0.0
        while not self.server.closing:
            done = run.done.is_set()  # read first: what is added before it is sent below
            n, d = len(run.times), len(run.decisions)
            if n > sent or d > decided:
                batch = {"start": sent, "steps": run.steps[sent:n],
                         "decisions": run.decisions[decided:d], "summary": run.summary}
                self._event("steps", batch)
                sent, decided, idle = n, d, 0.0
            elif done:
                self._event("end", {"steps": n, "summary": run.summary})
                return
            elif idle >= KEEPALIVE_S:
                self.wfile.write(b": keep-alive\n\n")
                self.wfile.flush()
                idle = 0.0
            with run.changed:
                run.changed.wait(EVENT_BATCH_S)
            idle += EVENT_BATCH_S

    def _event(self, name: str, data: Any) -> None:
        self.wfile.write(f"event: {name}\ndata: {json.dumps(data, separators=(',', ':'))}\n\n"
                         .encode())
        self.wfile.flush()


def _one(query: dict[str, list[str]], key: str) -> str | None:
    values = query.get(key)
    return values[-1] if values else None


def _int(query: dict[str, list[str]], key: str, default: int | None = None) -> int:
    text = _one(query, key)
    if text is None:
        if default is None:
            raise _BadQueryError(f"{key} is needed")
        return default
    try:
        return int(text)
    except ValueError:
        raise _BadQueryError(f"{key} is an integer, not {text!r}") from None


def _float(query: dict[str, list[str]], key: str) -> float:
    text = _one(query, key)
    if text is None:
        raise _BadQueryError(f"{key} is needed")
    try:
        value = float(text)
    except ValueError:
        raise _BadQueryError(f"{key} is a number, not {text!r}") from None
    if not math.isfinite(value):
        raise _BadQueryError(f"{key} is a finite number, not {text!r}")
    return value


def _api_run(run: RunData, query: dict[str, list[str]]) -> Any:
    return run.info()


def _api_frames(run: RunData, query: dict[str, list[str]]) -> Any:
    start = _int(query, "start", 0)
    stop = _int(query, "stop", start + 5000)
    return {"start": max(0, start), "frames": run.frames(start, stop)}


def _api_at(run: RunData, query: dict[str, list[str]]) -> Any:
    t = _float(query, "t")
    if not run.times:
        return {"index": None, "step": None}
    i = run.index_at(t)
    return {"index": i, "step": run.steps[i]}


def _api_decisions(run: RunData, query: dict[str, list[str]]) -> Any:
    start = max(0, _int(query, "start", 0))
    return {"start": start, "decisions": run.decisions[start:]}


def _api_state(run: RunData, query: dict[str, list[str]]) -> Any:
    robot = _one(query, "robot")
    if not robot:
        raise _BadQueryError("robot is needed")
    known = [r["id"] for r in (run.header or {}).get("robots", [])]
    if robot not in known:
        raise _BadQueryError(f"no robot {robot!r} in this run (robots: {', '.join(known)})")
    return run.state_at(robot, _float(query, "t"))


_API = {"run": _api_run, "frames": _api_frames, "at": _api_at, "decisions": _api_decisions,
        "state": _api_state}
