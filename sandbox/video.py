"""Frames (RGB uint8 arrays) to an MP4 (H.264, yuv420p) or a GIF, never half-written.

The video is written under a temporary name in its own folder (`.NAME.part.mp4`) and moved
into place when it is closed - on a normal finish and on Ctrl-C alike (close it in a `finally`,
or use the writer as a context manager), so an interrupted run's video holds the frames so far
and plays. MP4 goes through the ffmpeg that imageio-ffmpeg ships (libx264, yuv420p, CRF 20),
started in its own session so that a Ctrl-C at the terminal reaches us and not it; a frame is
handed to it whole (Ctrl-C is held back while a frame is written). GIF goes through imageio's
Pillow plugin. H.264 in yuv420p needs even sizes and players prefer multiples of 16: frames
must be sized so (render.frame_size does that).
"""

from __future__ import annotations

import os
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from sandbox.atomic import deferred_interrupts, part_path

FORMATS = (".mp4", ".gif")
CRF = 20


class VideoError(RuntimeError):
    pass


def check_path(path) -> str | None:
    """None if a video can be written at `path`, else what is wrong (one line)."""
    p = Path(path)
    if p.suffix.lower() not in FORMATS:
        return f"expected a file name ending in .mp4 or .gif, found {str(path)!r}"
    folder = p.parent if str(p.parent) else Path(".")
    if folder.exists() and not folder.is_dir():
        return f"{folder} is not a folder"
    return None


class VideoWriter:
    def __init__(self, path, fps: int, size: tuple[int, int]):
        self.path = Path(path)
        self.fps = int(fps)
        self.size = (int(size[0]), int(size[1]))
        self.kind = self.path.suffix.lower()
        if self.kind not in FORMATS:
            raise VideoError(check_path(path))
        if self.kind == ".mp4" and (self.size[0] % 16 or self.size[1] % 16):
            raise VideoError(
                f"an MP4 frame must be a multiple of 16 pixels each way, "
                f"found {self.size[0]}x{self.size[1]}"
            )
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.tmp = part_path(self.path, keep_suffix=True)
        self.frames = 0
        self.closed = False
        self._proc = None
        self._gif = None
        if self.kind == ".mp4":
            self._start_ffmpeg()

    def _start_ffmpeg(self):
        import imageio_ffmpeg

        w, h = self.size
        cmd = [
            imageio_ffmpeg.get_ffmpeg_exe(),
            "-y",
            "-loglevel",
            "error",
            "-f",
            "rawvideo",
            "-vcodec",
            "rawvideo",
            "-pix_fmt",
            "rgb24",
            "-s",
            f"{w}x{h}",
            "-r",
            str(self.fps),
            "-i",
            "-",
            "-an",
            "-vcodec",
            "libx264",
            "-pix_fmt",
            "yuv420p",
            "-crf",
            str(CRF),
            "-r",
            str(self.fps),
            "-f",
            "mp4",
            str(self.tmp),
        ]
        self._err = tempfile.TemporaryFile()
        with deferred_interrupts():
            self._proc = subprocess.Popen(
                cmd,
                stdin=subprocess.PIPE,
                stdout=subprocess.DEVNULL,
                stderr=self._err,
                start_new_session=True,
            )

    def write(self, frame: np.ndarray) -> None:
        if self.closed:
            raise VideoError("the video is closed")
        frame = np.ascontiguousarray(frame, dtype=np.uint8)
        if frame.shape != (self.size[1], self.size[0], 3):
            raise VideoError(
                f"expected a {self.size[0]}x{self.size[1]} RGB frame, found shape {frame.shape}"
            )
        with deferred_interrupts():  # a frame goes to ffmpeg whole, or not at all
            if self._proc is not None:
                try:
                    self._proc.stdin.write(frame.tobytes())
                except BrokenPipeError:
                    raise VideoError("ffmpeg stopped: " + self._stderr()) from None
            else:
                if self._gif is None:
                    import imageio.v3 as iio

                    self._gif = iio.imopen(self.tmp, "w", extension=".gif", plugin="pillow")
                self._gif.write(frame, duration=1000.0 / self.fps, loop=0)
            self.frames += 1

    def _stderr(self) -> str:
        self._err.seek(0)
        lines = self._err.read().decode(errors="replace").strip().splitlines()
        return lines[-1] if lines else "(no message)"

    def close(self) -> Path | None:
        """Finish the file and move it into place; the path, or None if no frame was written
        (then nothing is left behind)."""
        if self.closed:
            return self.path if self.frames else None
        self.closed = True
        with deferred_interrupts():
            if self._proc is not None:
                self._proc.stdin.close()
                rc = self._proc.wait()
                err = self._stderr()
                self._err.close()
                if rc != 0 and self.frames:
                    self.tmp.unlink(missing_ok=True)
                    raise VideoError(f"ffmpeg failed ({rc}): {err}")
            elif self._gif is not None:
                self._gif.close()
            if not self.frames:
                self.tmp.unlink(missing_ok=True)
                return None
            os.replace(self.tmp, self.path)
        return self.path

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def probe(path) -> tuple[int, float, tuple[int, int]]:
    """(frames, seconds, (width, height)) of a video file, read back with ffmpeg."""
    import imageio_ffmpeg

    frames, secs = imageio_ffmpeg.count_frames_and_secs(str(path))
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    reader.close()
    return frames, secs, tuple(meta["size"])


def read_frames(path) -> list[np.ndarray]:
    """Every frame of a video, decoded to RGB uint8 arrays (for tests and checks)."""
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    w, h = meta["size"]
    out = [np.frombuffer(b, np.uint8).reshape(h, w, 3) for b in reader]
    return out
