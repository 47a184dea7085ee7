"""Writes a run directory: ``metrics.csv`` (one row per sample, appended as it comes),
snapshots (``snapshots/t_<time>.npz`` and/or ParaView/VisIt files, :mod:`.snapshots`) at the
output times and every ``output.snapshot_every``, ``pipeline.json`` at start and
``result.json`` at the end. An interrupted or diverged run keeps everything written so far.
A restart (``resume_step``) keeps metrics.csv's rows before the checkpoint's step (rewritten
atomically) and appends after them (docs/metrics.md, "Checkpoint and restart").

Safe on a full disk: ``result.json``, ``pipeline.json`` and snapshots are written atomically
(a temporary file in the same directory, then ``os.replace``), so each is complete or absent;
a metrics row is one ``write`` and is truncated away if it fails part-way. The ``OSError``
(e.g. ``ENOSPC``) propagates: the job records it as the failure reason. A hidden reserve file
(:data:`RESERVE` bytes) held during the run is freed to let ``result.json`` fit on a full disk."""

import csv
import io
import json
import logging
import os
import subprocess
import uuid
from pathlib import Path

import numpy as np

log = logging.getLogger("taichi_sph2")

RESERVE = 16384  # bytes kept free for result.json until the run ends


def _write(fd: int, data) -> int:
    """The one low-level write of the writer (tests patch it to simulate a full disk)."""
    return os.write(fd, data)


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        view = view[_write(fd, view):]


def atomic_write(path: Path, data: bytes) -> None:
    """``path`` holds ``data`` completely or keeps what it held; no temporary file is left."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        try:
            _write_all(fd, data)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


class RunWriter:
    def __init__(self, run_dir: Path, formats=("npz",), dim: int = 2, resume_step=None):
        self.dir = Path(run_dir)
        self.dir.mkdir(parents=True, exist_ok=True)
        self._fd = None
        self._fields = None
        self._size = 0
        self.rows = 0
        self.formats = (formats,) if isinstance(formats, str) else tuple(formats)
        self.dim = dim
        self.resume = resume_step is not None
        self._snap = None  # the vtu/xdmf writer, opened at the first snapshot
        if self.resume:
            self._resume(int(resume_step))
        self._reserve = self.dir / ".result.json.reserve"
        try:
            atomic_write(self._reserve, bytes(RESERVE))
        except OSError:  # already full: result.json may not fit
            pass

    def row(self, row: dict) -> None:
        """Append one row as a single write; a failed write leaves the file as it was."""
        buf = io.StringIO()
        first = self._fd is None
        if first:
            self._fields = list(row)
        w = csv.DictWriter(buf, fieldnames=self._fields, extrasaction="ignore")
        if first:
            w.writeheader()
        w.writerow(row)
        data = buf.getvalue().encode()
        path = self.dir / "metrics.csv"
        if first:  # O_EXCL: never overwrite a metrics.csv that is already there
            self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_APPEND, 0o666)
        try:
            _write_all(self._fd, data)
        except OSError:
            try:
                os.ftruncate(self._fd, self._size)
                if first:
                    os.close(self._fd)
                    self._fd = None
                    path.unlink()  # only the header was being written: no empty file left
            except OSError:
                pass
            raise
        self._size += len(data)
        self.rows += 1

    def _resume(self, step: int) -> None:
        """Keep metrics.csv's header and rows with ``step`` below the checkpoint's (a cut
        row too is dropped), atomically; later rows append to it."""
        path = self.dir / "metrics.csv"
        if not path.exists():
            return
        lines = path.read_bytes().splitlines(keepends=True)
        if not lines or not lines[0].endswith(b"\n"):
            return
        fields = next(csv.reader([lines[0].decode()]))
        col = fields.index("step")
        keep = [lines[0]] + [ln for ln in lines[1:] if ln.endswith(b"\n") and
                             int(next(csv.reader([ln.decode()]))[col]) < step]
        data = b"".join(keep)
        if len(keep) != len(lines):
            atomic_write(path, data)
        self._fields, self._size, self.rows = fields, len(data), len(keep) - 1
        self._fd = os.open(path, os.O_WRONLY | os.O_APPEND)

    def snapshot(self, t: float, arrays: dict, step: int | None = None) -> None:
        """One snapshot in every ``output.format`` (``step`` names the vtu file)."""
        if "npz" in self.formats:
            d = self.dir / "snapshots"
            d.mkdir(exist_ok=True)
            buf = io.BytesIO()
            np.savez_compressed(buf, t=t, **arrays)
            atomic_write(d / f"t_{t:.4f}.npz", buf.getvalue())
        if any(f != "npz" for f in self.formats):
            if self._snap is None:
                from taichi_sph2.io.snapshots import SnapshotWriter

                self._snap = SnapshotWriter(self.dir, self.formats, self.dim, resume=self.resume)
            self._snap.write(t, 0 if step is None else step, arrays)

    def log_start(self, info: dict) -> None:
        """The pipeline and the allocated fields, before the first step."""
        atomic_write(self.dir / "pipeline.json", json.dumps(info, indent=2, default=str).encode())
        names = " -> ".join(e["name"] for e in info["pipeline"])
        log.info("pipeline: %s", names)
        state = info["regularizer_state"]
        log.info("allocated: %s%s", ", ".join(info["allocated_fields"]),
                 "; " + ", ".join(state) if state else "")

    def file(self, name: str, data: bytes) -> None:
        """A scene's end-of-run file (the cavity's centre lines) in the run directory,
        atomically."""
        atomic_write(self.dir / name, data)

    def result(self, payload: dict) -> None:
        """Write result.json; on a write error free the reserve and try once more."""
        data = json.dumps(payload, indent=2, default=str).encode()
        try:
            atomic_write(self.dir / "result.json", data)
        except OSError:
            if not self._reserve.exists():
                raise
            self._reserve.unlink(missing_ok=True)
            atomic_write(self.dir / "result.json", data)
        finally:
            self._reserve.unlink(missing_ok=True)

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None
        if self._snap is not None:
            self._snap.close()
            self._snap = None


def git_commit(where=None) -> str:
    """HEAD of the git checkout holding ``where`` (default: this package), with ``-dirty``
    appended when a tracked file differs from it (a run from an edited tree is not
    reproducible from the commit alone); ``unknown`` outside a git checkout."""
    try:
        here = Path(where) if where is not None else Path(__file__).resolve().parent

        def git(*args):
            return subprocess.run(["git", *args], cwd=here, capture_output=True, text=True,
                                  timeout=5).stdout.strip()

        head = git("rev-parse", "HEAD")
        if not head:
            return "unknown"
        return head + ("-dirty" if git("status", "--porcelain", "--untracked-files=no") else "")
    except Exception:
        return "unknown"
