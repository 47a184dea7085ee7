"""Writes a run directory. Rows are appended and flushed as they come, so a run that is
interrupted or diverges keeps everything written so far."""

import csv
import json
import subprocess
from pathlib import Path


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
            self._writer = csv.DictWriter(self._fh, fieldnames=list(row))
            self._writer.writeheader()
        self._writer.writerow(row)
        self._fh.flush()
        self.rows += 1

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
