"""Writes a run directory: ``metrics.csv`` (one row per sample, flushed as it comes),
``snapshots/t_<time>.npz`` at the output times, ``pipeline.json`` at start and
``result.json`` at the end. An interrupted or diverged run keeps everything written so far."""

import csv
import json
import logging
import subprocess
from pathlib import Path

import numpy as np

log = logging.getLogger("taichi_sph2")


class RunWriter:
    def __init__(self, run_dir: Path):
        self.dir = Path(run_dir)
        self.dir.mkdir(parents=True, exist_ok=True)
        self._fh = None
        self._writer = None
        self.rows = 0

    def row(self, row: dict) -> None:
        if self._writer is None:
            self._fh = open(self.dir / "metrics.csv", "w", newline="")
            self._writer = csv.DictWriter(self._fh, fieldnames=list(row), extrasaction="ignore")
            self._writer.writeheader()
        self._writer.writerow(row)
        self._fh.flush()
        self.rows += 1

    def snapshot(self, t: float, arrays: dict) -> None:
        d = self.dir / "snapshots"
        d.mkdir(exist_ok=True)
        np.savez_compressed(d / f"t_{t:.4f}.npz", t=t, **arrays)

    def log_start(self, info: dict) -> None:
        """The pipeline and the allocated fields, before the first step."""
        with open(self.dir / "pipeline.json", "w") as fh:
            json.dump(info, fh, indent=2, default=str)
        names = " -> ".join(e["name"] for e in info["pipeline"])
        log.info("pipeline: %s", names)
        state = info["regularizer_state"]
        log.info("allocated: %s%s", ", ".join(info["allocated_fields"]),
                 "; " + ", ".join(state) if state else "")

    def result(self, payload: dict) -> None:
        with open(self.dir / "result.json", "w") as fh:
            json.dump(payload, fh, indent=2, default=str)

    def close(self) -> None:
        if self._fh:
            self._fh.close()


def git_commit() -> str:
    try:
        here = Path(__file__).resolve().parent
        return subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True,
                              text=True, timeout=5).stdout.strip() or "unknown"
    except Exception:
        return "unknown"
