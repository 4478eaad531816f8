"""Time one animation frame the old way (every artist redrawn) and the new way (blitting).

Usage::

    python3 tools/bench_animation.py [RUN_DIR] [--frames N] [--old-rev REV]

``RUN_DIR`` is an output folder of ``mapfocus run SCENARIO --out DIR`` (its
``trace.jsonl`` is read); without it the shipped foraging scenario is run for
60 s into a temporary folder. The old path is ``mapfocus/pictures.py`` (since
moved to ``mapfocus/viz/arena.py``) as it was at git revision ``REV`` (before
frames were blitted), loaded from
``git show`` as a separate module; the new path is the installed
``mapfocus.viz.arena``. Both write a GIF of the same ``N`` frames in this one
process, one after the other; the script prints each one's seconds per frame
and the ratio. Nothing here is asserted: wall-clock times belong in a
benchmark, not in the tests.
"""

from __future__ import annotations

import argparse
import importlib.util
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from types import ModuleType
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
#: The last revision whose animate() redrew every artist of every frame.
OLD_REV = "d52de0c"
#: Where the pictures module was at OLD_REV (the layer subpackages came later).
OLD_PATH = "mapfocus/pictures.py"


def load_old(rev: str) -> ModuleType:
    """:data:`OLD_PATH` at git revision ``rev``, as module ``_old_pictures``."""
    source = subprocess.run(["git", "show", f"{rev}:{OLD_PATH}"], cwd=ROOT,
                            check=True, capture_output=True, text=True).stdout
    spec = importlib.util.spec_from_loader("_old_pictures", loader=None)
    assert spec is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[module.__name__] = module  # dataclasses look their module up
    exec(compile(source, f"{rev}:{OLD_PATH}", "exec"), module.__dict__)
    return module


def per_frame(pictures: Any, trace_path: Path, n: int, out: Path) -> tuple[float, int]:
    """Seconds per frame of ``pictures.animate`` on ``n`` frames of the trace, and the count."""
    trace = pictures.read_trace(trace_path)
    last = list(trace)
    every = (last[-1].t - last[0].t) / max(n - 2, 1)
    frames = list(pictures.sample_frames(last, every))
    start = time.perf_counter()
    pictures.animate(trace.header, frames, out)
    return (time.perf_counter() - start) / len(frames), len(frames)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("run_dir", nargs="?", type=Path)
    parser.add_argument("--frames", type=int, default=100)
    parser.add_argument("--old-rev", default=OLD_REV)
    args = parser.parse_args()
    from mapfocus.viz import arena as pictures
    old = load_old(args.old_rev)
    with tempfile.TemporaryDirectory() as tmp:
        run_dir = args.run_dir
        if run_dir is None:
            run_dir = Path(tmp) / "run"
            subprocess.run([sys.executable, "-c", "from mapfocus.cli import main; main()",
                            "run", str(ROOT / "scenarios" / "foraging.yaml"),
                            "--time-limit", "60", "--out", str(run_dir), "--quiet"],
                           check=True, stdout=subprocess.DEVNULL)
        trace = run_dir / "trace.jsonl"
        old_s, n_old = per_frame(old, trace, args.frames, Path(tmp) / "old.gif")
        new_s, n_new = per_frame(pictures, trace, args.frames, Path(tmp) / "new.gif")
    print(f"trace       {trace}")
    print(f"old ({args.old_rev})  {old_s * 1000:7.1f} ms/frame  ({n_old} frames)")
    print(f"new         {new_s * 1000:7.1f} ms/frame  ({n_new} frames)")
    print(f"speed-up    {old_s / new_s:7.1f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
