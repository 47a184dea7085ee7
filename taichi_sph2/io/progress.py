"""Progress of a long run on a terminal (``rich``, on stderr): simulated time, steps per
second, the current error and an ETA. Quiet unless enabled (the entry point enables it for a
single run whose stderr is a terminal; never in a sweep or under a launcher)."""

import time


class RunProgress:
    def __init__(self, enabled: bool, console=None):
        self.enabled = enabled
        self._console = console
        self._bar = None
        self._err = "-"

    def start(self, info: dict) -> None:
        n = int(info.get("n_steps") or 0)
        if not self.enabled or n == 0:
            return
        from rich.console import Console
        from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

        self._bar = Progress(
            TextColumn("t = {task.fields[t]:.4g} / {task.fields[t_end]:.4g}"), BarColumn(),
            TextColumn("{task.fields[rate]} steps/s  {task.fields[err]}  ETA"),
            TimeRemainingColumn(), console=self._console or Console(stderr=True),
            transient=True, redirect_stdout=False, redirect_stderr=False)
        self._bar.start()
        self._task = self._bar.add_task("run", total=n + 1, t=0.0, t_end=n * info["dt"],
                                        rate="-", err=self._err)
        self._t0 = time.perf_counter()

    def step(self, step: int, t: float) -> None:
        if self._bar is None:
            return
        el = time.perf_counter() - self._t0
        rate = f"{(step + 1) / el:.3g}" if el > 0 else "-"
        self._bar.update(self._task, completed=step + 1, t=t, rate=rate, err=self._err)

    def row(self, row: dict) -> None:
        for k in ("err_grad_vx", "err_u"):
            if k in row:
                self._err = f"{k}={row[k]:.3g}"
                break

    def close(self) -> None:
        if self._bar is not None:
            self._bar.stop()
            self._bar = None
