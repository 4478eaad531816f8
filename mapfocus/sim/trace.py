"""The digest of a run's trace: one SHA-256, computed one way for every world.

A trace is a sequence of text lines, one per record (the pymunk simulator
writes canonical JSON, :func:`trace_line`; the kinematic backend writes
:meth:`~mapfocus.sim.kinematic.StepRecord.line`). Its digest is the SHA-256
of every line followed by a newline -- exactly the bytes of the trace file
up to the line digested last -- so equal runs give equal digests, bit for
bit, and ``sha256sum`` of a trace file without its summary line agrees.

>>> digest = TraceDigest()
>>> digest.add(trace_line({"type": "header", "seed": 1}))
>>> digest.hexdigest() == trace_sha256(['{"seed":1,"type":"header"}'])
True
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable, Mapping
from typing import Any

__all__ = ["TraceDigest", "trace_line", "trace_sha256"]


def trace_line(record: Mapping[str, Any]) -> str:
    """A trace record as its canonical JSON line (exact float reprs, sorted keys)."""
    return json.dumps(record, sort_keys=True, separators=(",", ":"), allow_nan=False)


class TraceDigest:
    """The SHA-256 of trace lines fed one at a time (a trace that streams)."""

    def __init__(self) -> None:
        self._sha = hashlib.sha256()

    def add(self, line: str) -> None:
        """Digest one line (its newline is added here)."""
        self._sha.update(line.encode())
        self._sha.update(b"\n")

    def hexdigest(self) -> str:
        """The digest of every line added so far."""
        return self._sha.hexdigest()


def trace_sha256(lines: Iterable[str]) -> str:
    """The digest of ``lines``, as :class:`TraceDigest` makes it."""
    digest = TraceDigest()
    for line in lines:
        digest.add(line)
    return digest.hexdigest()
