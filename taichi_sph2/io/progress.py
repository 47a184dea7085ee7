"""Progress of a long run: simulated time, steps per second, the current error and an ETA.

``mode``: ``"bar"`` (or True), a ``rich`` bar on stderr, for a single run whose stderr is a
terminal; ``"log"``, one line through the ``taichi_sph2`` logger at every ``LOG_EVERY`` of
the run's steps (and at its last), for output that is not a terminal: a sweep's jobs, a
cluster log, ``> log`` (each job's ``taichi_sph2.log`` holds them too); ``"off"`` (or False,
None), nothing. The entry point chooses (taichi_sph2/__main__.py)."""

import logging
import time

#: the fraction of the run's steps between two progress lines in ``log`` mode
LOG_EVERY = 0.1


class RunProgress:
    def __init__(self, mode="off", console=None):
        self.mode = {True: "bar", False: "off", None: "off"}.get(mode, mode)
        if self.mode not in ("bar", "log", "off"):
            raise ValueError(f"progress mode {mode!r} is not one of bar, log, off")
        self.enabled = self.mode != "off"
        self._console = console
        self._bar = None
        self._log = None
        self._err = "-"

    def start(self, info: dict) -> None:
        n = int(info.get("n_steps") or 0)
        if not self.enabled or n == 0:
            return
        if self.mode == "log":
            self._log = {"n": n, "dt": float(info["dt"]), "t0": time.perf_counter(),
                         "first": None, "next": None}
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
        if self._log is not None:
            self._log_step(step, t)
            return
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

    def _log_step(self, step: int, t: float) -> None:
        g = self._log   # ``step`` steps are done at ``t`` (the run loop's step 0 is t = 0)
        if g["first"] is None:   # a restart starts past step 0: count from where it began
            g["first"], g["t0"] = step, time.perf_counter()   # the rate without the setup
            g["next"] = step + max(1, int(round(LOG_EVERY * g["n"])))
            return
        done = step
        if done < min(g["next"], g["n"]):
            return
        g["next"] = done + max(1, int(round(LOG_EVERY * g["n"])))
        el = time.perf_counter() - g["t0"]
        rate = (done - g["first"]) / el if el > 0 else float("nan")
        eta = (g["n"] - done) / rate if rate > 0 else float("nan")
        logging.getLogger("taichi_sph2").info(
            "progress: t = %.4g / %.4g (%d %%), %.3g steps/s, ETA %.0f s, %s", t,
            g["n"] * g["dt"], round(100 * done / g["n"]), rate, eta, self._err)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.stop()
            self._bar = None
