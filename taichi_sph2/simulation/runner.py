"""The run loop shared by every scene (docs/isph.md §9): builds the pipeline from the scene's
effect list, allocates only what those effects write, steps in time, hands every metrics
sample to the scene's observers (:mod:`taichi_sph2.metrics.observers`), writes rows and
snapshots as they come, and ends with a status (ok, diverged, interrupted) instead of raising.
Checkpoints (state at the start of a step) go to ``on_checkpoint`` every ``checkpoint_every``,
at an interrupt and before the last step; ``resume`` continues from one (docs/metrics.md,
"Checkpoint and restart"). Nothing here knows a scene, an effect or a regularizer by name."""

import time
from dataclasses import dataclass, field

import numpy as np

from taichi_sph2.effects import ParticleState, Pipeline, StepContext
from taichi_sph2.metrics.observers import Sample, observe, observers_for
from taichi_sph2.time.stepping import TimeStepping


@dataclass
class RunSpec:
    """What :mod:`taichi_sph2.config.build` built: the scene (its class and validated values),
    the scheme, the kernel, the regularizer (a partial: the dimension and the run's dt are
    bound in :func:`build`), the time stepping and the output and neighbour settings."""

    scene: str  # the scene's name (scene.name)
    scene_params: dict
    scene_class: type
    scheme: object  # taichi_sph2.schemes.base.Scheme
    kernel: object  # taichi_sph2.kernels.base.SPHKernel (name, support_factor, h_over_dx)
    regularizer: object  # a partial of a Regularizer class (dim, dt bound at build)
    time: TimeStepping = field(default_factory=TimeStepping)
    output: object = None  # taichi_sph2.io.output.OutputSettings
    neighbors: object = None  # taichi_sph2.particles.neighbors.NeighborSettings
    resume: object = None  # a checkpoint file to continue from (io.checkpoint)
    objective: object = None  # taichi_sph2.io.objective.Objective, its metric resolved

    def __post_init__(self):
        from taichi_sph2.io.output import OutputSettings
        from taichi_sph2.particles.neighbors import NeighborSettings

        self.output = self.output if self.output is not None else OutputSettings()
        self.neighbors = self.neighbors if self.neighbors is not None else NeighborSettings()

    # the output settings the job and the writer read
    @property
    def format(self) -> tuple:
        return self.output.formats

    @property
    def checkpoint_every(self):
        return self.output.checkpoint_every


def _setup(spec: RunSpec):
    """The scene's particles, domain and exact solution (NumPy only)."""
    from taichi_sph2.scenes.base import build_scene

    return build_scene(spec.scene_class, spec.scene_params,
                       support=spec.kernel.support_factor * spec.kernel.h_over_dx)


def _operators(spec, sc, h, dt):
    """The operator service in the scene's dimension, given the run's ``dt`` (kalman's
    Q = q dt: the step the run will take)."""
    from taichi_sph2.operators.service import Operators
    from taichi_sph2.regularizers import bind_regularizer

    nb = spec.neighbors
    return Operators(sc.dim, spec.kernel.name, bind_regularizer(spec.regularizer, sc.dim, dt),
                     None, h, sc.dx, sc.domain, nb.capacity, lam_A=nb.lam_A,
                     on_overflow=nb.on_overflow, dt=dt, support=spec.scheme.support)


def build(spec: RunSpec, dt_n=None):
    """Scene, state, pipeline and context; nothing is allocated for effects not named.
    ``dt_n``: ``(dt, n_steps)`` of a restart (the checkpoint's dt)."""
    sc = _setup(spec)
    state = ParticleState(len(sc.x), sc.dim, kind=sc.kind)
    state["x"] = sc.x.copy()
    state["V"] = sc.V.copy()
    state["ids"] = np.arange(len(sc.x))
    pipeline = Pipeline(spec.scheme.pipeline(sc), provided=("x", "V", "ids", "kind") + tuple(sc.initial))
    h = spec.kernel.h_over_dx * sc.dx
    dt, n_steps = dt_n or spec.time.resolve(sc.t_end, sc.exact, h)  # CFL: from the scene
    ctx = StepContext(exact=sc.exact, wrap=sc.domain.wrap, dt=dt, n_steps=n_steps)
    if pipeline.needs_operators:
        ctx.ops = _operators(spec, sc, h, dt)
    pipeline.setup(state, ctx)
    read = {f for e in pipeline.effects for f in e.reads}
    for name, init in sc.initial.items():
        if name in state:
            state[name][:] = init(state["x"])
        elif name in read:   # read but written by no effect (a scheme without a pressure solve)
            state[name] = np.array(init(state["x"]), dtype=np.float64)
    return sc, state, pipeline, ctx


def _cadence(every_s, dt) -> int | None:
    """Steps between events ``every_s`` simulated seconds apart (rounded like metrics_every)."""
    return None if every_s is None else max(1, int(round(every_s / dt)))


def run(spec: RunSpec, on_row=None, on_snapshot=None, should_stop=lambda: False,
        on_start=None, on_step=None, on_checkpoint=None, on_file=None):
    """Run to ``t_end``; ``on_row``/``on_snapshot(t, arrays, step)`` receive rows and arrays
    as they appear, ``on_step(step, t)`` is called after every completed step (progress
    display), ``on_checkpoint(step, t, reason, arrays, dt)`` a checkpoint's arrays,
    ``on_file(name, data)`` the files of the scene's ``outputs`` after an ok run."""
    from taichi_sph2.io import checkpoint

    start = 0
    if spec.resume is not None:  # the checkpoint's dt (config.build checked t_end against it)
        saved, meta = checkpoint.load(spec.resume)
        start, dt = int(meta["step"]), float(meta["dt"])
        sc, state, pipeline, ctx = build(spec, (dt, int(round(spec.scene_params["t_end"] / dt))))
        checkpoint.restore(saved, state, pipeline, ctx)
    else:
        sc, state, pipeline, ctx = build(spec)
    dt, n_steps = ctx.dt, ctx.n_steps
    every = max(1, int(round(spec.output.metrics_every / dt))) if n_steps else 1
    out_steps = {int(round(t / dt)) for t in spec.output.output_times if t <= sc.t_end + 1e-12} \
        if n_steps else {0}
    snap_every = _cadence(spec.output.snapshot_every, dt) if spec.output.snapshots else None
    ck_every = _cadence(spec.output.checkpoint_every, dt) if on_checkpoint else None
    info = {"n_particles": len(sc.x), "n_steps": n_steps, "dt": dt,
            "scheme": spec.scheme.describe(), "pipeline": pipeline.describe(), "allocated_fields": state.allocated(),
            "regularizer_state": ctx.ops.allocated_state() if ctx.ops else []}
    if start:
        info["restart_step"] = start
    if on_start:
        on_start(info)
    t_wall0 = time.perf_counter()
    status, extra = _loop(spec, sc, state, pipeline, ctx, n_steps, dt, every, out_steps,
                          on_row, on_snapshot, should_stop, t_wall0, on_step,
                          start=start, snap_every=snap_every, ck_every=ck_every,
                          on_checkpoint=on_checkpoint)
    info.update(extra)
    if status == "ok":  # the scene's own end-of-run files and result.json entries
        files, more = spec.scene_class.outputs(sc, state, ctx)
        for name, data in files.items():
            if on_file:
                on_file(name, data)
        info.update(more)
    info["regularizer_state"] = ctx.ops.allocated_state() if ctx.ops else []
    info["wall_per_effect_s"] = dict(pipeline.wall)
    info["wall_loop_s"] = time.perf_counter() - t_wall0
    return status, info


def _loop(spec, sc, state, pipeline, ctx, n_steps, dt, every, out_steps, on_row, on_snapshot,
          should_stop, t_wall0, on_step=None, start=0, snap_every=None, ck_every=None,
          on_checkpoint=None):
    from taichi_sph2.io.checkpoint import collect

    observers = observers_for(sc.exact)
    ke_rows: list = []  # (t, ke) of the rows, for a scene's steady-state stop

    def save(step, t, reason):
        if on_checkpoint:
            on_checkpoint(step, t, reason, collect(state, pipeline, ctx), dt)

    for step in range(start, n_steps + 1):
        t = step * dt
        ctx.t, ctx.step = t, step
        is_row = step % every == 0 or step in out_steps or step == n_steps
        is_snap = spec.output.snapshots and (step in out_steps or
                                      (snap_every is not None and step % snap_every == 0))
        ctx.is_sample_step = is_row or is_snap
        if should_stop():
            save(step, t, "interrupt")
            return "interrupted", {"t_stop": t, "reason": "signal"}
        if step == n_steps or (ck_every and step > start and step % ck_every == 0):
            save(step, t, "end" if step == n_steps else "periodic")
        x_n = state["x"].copy() if ctx.is_sample_step else None  # metrics need x^n, u^n
        u_n = state["u"].copy() if ctx.is_sample_step and "u" in state else None
        ctx.records = {}
        ctx.step_perm = None
        try:
            pipeline.run(state, ctx)
        except FloatingPointError as exc:
            return "diverged", {"t_fail": t, "reason": str(exc)}
        if "u" in state and not np.all(np.isfinite(state["u"])):
            return "diverged", {"t_fail": t, "reason": "non-finite velocity"}
        if not np.all(np.isfinite(state["x"])):
            return "diverged", {"t_fail": t, "reason": "non-finite positions"}
        if ctx.step_perm is not None and x_n is not None:  # a reorder effect ran: follow it
            x_n = x_n[ctx.step_perm]
            u_n = None if u_n is None else u_n[ctx.step_perm]
        if on_step:
            on_step(step, t)
        if step == start:
            first_step_s = time.perf_counter() - t_wall0
        if ctx.is_sample_step:
            row, arrays = _row(spec, sc, state, ctx, pipeline, t, step, x_n, u_n, step in out_steps,
                               observers)
            row["wall_total_s"] = time.perf_counter() - t_wall0
            row["wall_first_step_s"] = first_step_s  # includes kernel compilation
            if on_row and is_row:
                on_row(row)
            if on_snapshot and is_snap:
                on_snapshot(t, {"x": x_n, "ids": state["ids"], "V": state["V"],
                                "kind": state["kind"], **arrays}, step)
            errs = [row.get("err_grad_vx", 0.0), row.get("err_lap_vx", 0.0), row.get("err_u", 0.0)]
            if not np.all(np.isfinite(errs)):
                return "diverged", {"t_fail": t, "reason": "non-finite error"}
            if max(errs) > spec.output.diverge_threshold:
                return "diverged", {"t_fail": t,
                                    "reason": f"error {max(errs):.3g} above {spec.output.diverge_threshold}"}
            reason = _unphysical(spec.output, sc.exact, row, pipeline.prescribed)
            if reason:
                return "diverged", {"t_fail": t, "reason": reason}
            if sc.steady is not None and is_row and "ke" in row:
                reason = _steady(ke_rows, t, row["ke"], *sc.steady)
                if reason:
                    return "ok", {"t_stop": t, "stop": "steady", "reason": reason}
    return "ok", {}


def _unphysical(out, exact, row, prescribed=frozenset()) -> str | None:
    """A flow that gained energy or speed it cannot have (docs/metrics.md §6): the kinetic
    energy above ``(1 + energy_margin)`` times that of the exact velocity at the same particles
    (``ke_exact_discrete``: like with like, so the layout's quadrature error is not judged; the
    continuum's ``ke_exact`` where a row has no discrete one), or max |u| above ``umax_factor``
    times the exact max |u| at t = 0. A run whose operators froze at an error of 1 while |u|
    overflowed is caught here even though no error passes the threshold. A velocity the
    pipeline ``prescribed`` (a kinematic scene's exact field) is not judged: it cannot diverge."""
    if "u" in prescribed:
        return None
    ke = row.get("ke")
    ke_ex = row.get("ke_exact_discrete", row.get("ke_exact"))
    if ke is not None and ke_ex is not None and np.isfinite(ke_ex) and ke_ex > 0:
        if not np.isfinite(ke) or ke > (1.0 + out.energy_margin) * ke_ex:
            return (f"kinetic energy {ke:.4g} above (1 + output.energy_margin = "
                    f"{1.0 + out.energy_margin:g}) x the exact field's {ke_ex:.4g} on the "
                    f"same particles")
    umax = row.get("umax")
    # without an exact solution (the cavity) the scale is the scene's velocity U
    u0 = float(exact.umax(0.0)) if hasattr(exact, "umax") else getattr(exact, "U", None)
    if umax is not None and u0 is not None:
        if not np.isfinite(umax) or umax > out.umax_factor * u0:
            return f"max |u| {umax:.4g} above output.umax_factor = {out.umax_factor:g} x {u0:.4g}"
    return None


def _steady(ke_rows, t, ke, window, tol) -> str | None:
    """A steady state (docs/walls.md §3): the mean kinetic energy of the rows in the last
    ``window`` seconds differs from that of the window before by at most ``tol`` of it (means,
    so that the particle noise of single rows cannot stop a run that still spins up); None
    before two windows."""
    ke_rows.append((t, ke))
    if t < 2.0 * window - 1e-9:
        return None
    last = [k for s, k in ke_rows if s > t - window + 1e-9]
    prev = [k for s, k in ke_rows if t - 2.0 * window + 1e-9 < s <= t - window + 1e-9]
    m1, m0 = float(np.mean(last)), float(np.mean(prev)) if prev else float("nan")
    if not (np.isfinite(m0) and np.isfinite(m1) and m1 > 0):
        return None
    rel = abs(m1 - m0) / m1
    if rel <= tol:
        return (f"steady state: the mean kinetic energy changed by {rel:.3g} (relative) "
                f"between the last two windows of scene.steady_window = {window:g} s, below "
                f"scene.steady_tol = {tol:g}")
    return None


def _row(spec, sc, state, ctx, pipeline, t, step, x_n, u_n, is_output, observers=None):
    """One metrics row: time, step, then every observer's columns (metrics.observers)."""
    row = {"t": round(t, 12), "step": step, "output": bool(is_output)}
    s = Sample(t=t, state=state, ctx=ctx, pipeline=pipeline, x=x_n, u=u_n, exact=sc.exact,
               volume=sc.volume)
    arrays = observe(observers if observers is not None else observers_for(sc.exact), s, row)
    return row, arrays
