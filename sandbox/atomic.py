"""Writing files so that none is ever half-written, even when Ctrl-C lands mid-write.

Every output goes to a temporary name beside its final one (`NAME.part`, or `.NAME.part.EXT`
where a tool needs to see the extension) and is moved into place with os.replace. A Ctrl-C
(or SIGTERM, which the CLI maps to KeyboardInterrupt) that arrives while a file is being written
is held back until the write and the move are done, then raised: the run stops cleanly and no
`.part` file is left behind.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
from pathlib import Path

_HELD = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def deferred_interrupts():
    """Hold SIGINT / SIGTERM until the block ends, then act on the first one that came.

    Outside the main thread (where Python cannot change signal handlers) the block runs as is.
    Nested use is fine: the inner block leaves the outer one's handlers in place."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[tuple[int, object]] = []
    previous = {}

    def hold(signum, frame):
        caught.append((signum, frame))

    try:
        for s in _HELD:
            previous[s] = signal.getsignal(s)
            signal.signal(s, hold)
    except ValueError:  # not the main interpreter (embedded): nothing to hold
        for s, h in previous.items():
            signal.signal(s, h)
        yield
        return
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
        if caught:
            signum, frame = caught[0]
            handler = previous.get(signum)
            if callable(handler):
                handler(signum, frame)
            elif handler == signal.SIG_DFL and signum == signal.SIGINT:
                raise KeyboardInterrupt
            elif handler == signal.SIG_DFL:
                signal.raise_signal(signum)


def part_path(path: Path, keep_suffix: bool = False) -> Path:
    """The temporary name a file is written under: NAME.part, or .STEM.part.EXT when the
    writer (ffmpeg, an image library) picks the format from the extension."""
    path = Path(path)
    if keep_suffix:
        return path.with_name(f".{path.stem}.part{path.suffix}")
    return path.with_name(path.name + ".part")


def write_bytes(path: Path, data: bytes) -> None:
    """`data` to `path` through a temporary file, with Ctrl-C held back while it is written."""
    path = Path(path)
    tmp = part_path(path)
    with deferred_interrupts():
        with open(tmp, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)


def write_text(path: Path, text: str) -> None:
    write_bytes(path, text.encode("utf-8"))


def make_out_dir(out: Path) -> str | None:
    """Make an output folder (and its parents); the one-line --out complaint if it cannot be."""
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        return f"--out {out}: expected a folder that can be written, found: {exc.strerror}"
    return None
