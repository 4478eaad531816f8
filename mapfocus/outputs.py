"""Output paths checked before any work: one place for every command that writes.

``mapfocus run --out DIR``, ``plot -o DIR``, ``export -o DIR``, ``reproduce
-o DIR``, ``report -o FILE``, ``graph -o FILE`` and ``schema --out FILE``
write where the user says. A path that cannot be written (a file where a
folder is wanted, a folder where a file is wanted, a parent that is a file,
a read-only filesystem, an empty path) used to surface only when the run or
the sweep was over, as an ``OSError`` and an internal error. These checks
run when the command line is parsed (they are argparse ``type=`` functions),
so the mistake is one line naming the flag and the path, exit 2, before any
time is spent and before anything is written.

A missing folder is not a mistake: every command makes the folders it needs
(``mkdir -p``), so the check only asks whether they *could* be made. It
finds the nearest folder that exists and tries to make (and at once remove)
a temporary folder in it. That is the only way to know: permission bits say
nothing to root, and a read-only mount or a pseudo-filesystem (``/proc``,
``/sys``) refuses writes whatever the bits say.

>>> import tempfile, os
>>> with tempfile.TemporaryDirectory() as tmp:
...     check_dir(os.path.join(tmp, "new", "run")) == os.path.join(tmp, "new", "run")
...     afile = os.path.join(tmp, "notes.txt")
...     open(afile, "w").close()
...     try:
...         check_dir(afile)
...     except OutputPathError as exc:
...         print(str(exc).replace(tmp, "TMP"))
True
'TMP/notes.txt' is a file, not a folder
"""

from __future__ import annotations

import argparse
import os
import tempfile
from collections.abc import Callable

from mapfocus.errors import MapFocusError

__all__ = ["OutputPathError", "check_dir", "check_file", "dir_arg", "file_arg", "make_parent"]


class OutputPathError(MapFocusError, ValueError):
    """An output path that cannot be written; the message names it and why."""


def check_dir(path: str) -> str:
    """``path`` if it is (or can be made as) a writable folder; else
    :class:`OutputPathError`. Nothing is left behind either way."""
    _check_text(path, "a folder")
    if os.path.lexists(path) and not os.path.isdir(path):
        raise OutputPathError(f"'{path}' is a file, not a folder")
    _check_creatable(path, path)
    return path


def check_file(path: str, *, example: str = "out.txt") -> str:
    """``path`` if a file can be written there (made, or overwritten); else
    :class:`OutputPathError`. ``example`` is a file name the hint suggests
    when ``path`` is a folder.

    >>> check_file("")
    Traceback (most recent call last):
    ...
    mapfocus.outputs.OutputPathError: an empty path: name a file
    """
    _check_text(path, "a file")
    if os.path.isdir(path):
        raise OutputPathError(f"'{path}' is a folder, not a file; name a file in it, "
                              f"e.g. {os.path.join(path, example)}")
    if path.endswith(("/", os.sep)):
        raise OutputPathError(f"'{path}' ends in '/' (a folder); name a file, "
                              f"e.g. {os.path.join(path, example)}")
    if os.path.exists(path):
        # An existing file (or device: -o /dev/stdout) is written over: the
        # permission bits are what open() checks. What they do not say (root
        # on a read-only mount) fails at the write, which the CLI reports as
        # a one-line error too.
        if not os.access(path, os.W_OK):
            raise OutputPathError(f"'{path}' is not writable")
        return path
    _check_creatable(os.path.dirname(path) or os.curdir, path)
    return path


def make_parent(path: str) -> str:
    """Make the folders ``path`` (an output file checked by :func:`check_file`)
    goes in, as the folder outputs' commands make theirs; returns ``path``."""
    folder = os.path.dirname(path)
    if folder:
        os.makedirs(folder, exist_ok=True)
    return path


def dir_arg(text: str) -> str:
    """An argparse ``type=`` for an output folder: argparse's error names the flag."""
    try:
        return check_dir(text)
    except OutputPathError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def file_arg(example: str = "out.txt") -> Callable[[str], str]:
    """An argparse ``type=`` for an output file, ``example`` its hint's file name."""
    def parse(text: str) -> str:
        try:
            return check_file(text, example=example)
        except OutputPathError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
    return parse


def _check_text(path: str, what: str) -> None:
    if not path:
        raise OutputPathError(f"an empty path: name {what}")
    if "\0" in path:  # only reachable from Python: a shell cannot pass one
        raise OutputPathError(f"{path!r} holds a NUL byte, which no path can")


def _check_creatable(folder: str, target: str) -> None:
    """``folder`` exists writable, or its nearest existing ancestor is a
    folder in which the missing part can be made; errors name ``target``,
    the path the user gave."""
    existing = _nearest_existing(folder)
    if not os.path.isdir(existing):
        raise OutputPathError(f"'{target}' cannot be made: '{existing}' is a file, "
                              "not a folder")
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".mapfocus-check-", dir=existing))
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        where = "" if os.path.abspath(existing) == os.path.abspath(target) else \
            f": nothing can be made in '{existing}'"
        raise OutputPathError(f"'{target}' is not writable{where} ({reason})") from None


def _nearest_existing(path: str) -> str:
    """The longest prefix of ``path`` that exists (``path`` itself, or the
    current folder for a relative path none of whose parts exist)."""
    current = os.path.abspath(path) if os.path.isabs(path) else path
    while current and not os.path.lexists(current):
        parent = os.path.dirname(current.rstrip(os.sep)) if current.rstrip(os.sep) else ""
        if parent == current:
            break
        current = parent
    return current or os.curdir
