"""The golden outputs that tests/test_golden.py compares against (refactoring guard).

    python scripts/make_golden.py --check               # compare the code with tests/golden/
    python scripts/make_golden.py --list                # every case and whether its file exists
    python scripts/make_golden.py --add                 # write the cases that have no file yet
    python scripts/make_golden.py --case 'cavity__*'    # (re)write the cases matching a pattern
    python scripts/make_golden.py --deviations d.json   # how far each case is from its file

Golden data: the metrics.csv of a debug=tiny run (timing columns dropped) of every scene with
its default scheme and, for the Taylor-Green scene, every dynamic scheme of the ``scheme``
group, for a set of regularizers per case (every regularizer where the run is cheap), and
every output of ``evaluate_operators`` on a seeded disordered 2D and 3D periodic layout for
every regularizer. The cases are derived from conf/ (every scene, every scheme preset), so
a new scene or scheme is a case without a file, which tests/test_golden.py reports until
``--add`` writes it. Rewrite a case only in a commit whose purpose is to change its numbers,
and say why in the commit; tests/golden/SOURCE records the commit each file was written at.
"""

import argparse
import fnmatch
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "golden"
CONF = ROOT / "conf"
sys.path[:0] = [str(ROOT / "tests"), str(ROOT)]
os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "0")

FIELDS = ("gradient1", "gradient2", "hessian", "laplacian", "laplacian_ni", "cond", "lam",
          "lam_fields", "dH", "flags", "n_neighbors", "M")
#: the regularizers of a scene whose every case is cheap: all of them (adaptive_paper and
#: kalman_ungated besides the classes' own); elsewhere the full inverse and the automatic rule
ALL_REGS_SCENES = ("static_disorder", "taylor_green", "taylor_green_kinematic",
                   "taylor_green_shifted")
FEW_REGS = ("none", "adaptive")
#: schemes compared to their solvers' tolerance (tests/tolerances.py, GOLDEN_SOLVER_REL): the
#: accurate scheme's solves are preconditioned by factors of earlier steps (the orthogonal
#: projection, the hyperviscosity); the free-surface impact schemes' BiCGSTAB on the dam break's
#: pressure rows (Dirichlet and wall rows) takes another number of iterations on another SIMD
#: path of NumPy (76 against 72 at t = 0), so its answer moves inside the solve's rtol
SOLVER_TOLERANCE_SCHEMES = ("accurate", "free_surface_impact", "free_surface_impact_sph2")


def _options(group: str) -> list[str]:
    return sorted(p.stem for p in (CONF / group).glob("*.yaml"))


def regularizers() -> list[str]:
    from taichi_sph2.regularizers import REGULARIZERS

    return sorted(REGULARIZERS) + ["adaptive_paper", "kalman_ungated"]


def default_scheme(scene: str) -> str:
    from helpers import compose_cfg

    return str(compose_cfg([f"scene={scene}"]).scheme.label)


def dynamic_schemes() -> list[str]:
    """The scheme presets that run the incompressible step (their class is ISPH)."""
    from helpers import compose_cfg

    out = []
    for name in _options("scheme"):   # the composed preset's class (a preset may extend another)
        target = compose_cfg([f"scheme={name}"]).scheme._target_
        if target.endswith(".ISPH") and name != "walls":  # walls: the cavity's own
            out.append(name)
    return out


def cases() -> list[tuple]:
    """``("run", scene, scheme, reg)`` and ``("api", dim, reg)``."""
    regs = regularizers()
    out = []
    for scene in _options("scene"):
        schemes = [default_scheme(scene)]
        if scene == "taylor_green":
            # every dynamic scheme the scene accepts (free_surface_impact clips a pressure
            # that a periodic scene defines up to a constant: refused, so not a case here)
            schemes += [s for s in dynamic_schemes() if s not in schemes and fits(scene, s)]
        for scheme in schemes:
            # every regularizer where the run is cheap: not with the accurate scheme (its
            # solves; the regularizers' numbers are guarded on the paper's scheme)
            full = (scene in ALL_REGS_SCENES and scheme == default_scheme(scene)
                    and scheme not in SOLVER_TOLERANCE_SCHEMES) \
                or (scene == "taylor_green" and scheme == "paper")
            for reg in (regs if full else FEW_REGS):
                out.append(("run", scene, scheme, reg))
    covered = {c[2] for c in out}
    for scheme in _options("scheme"):   # a scheme no scene defaults to and not an ISPH one:
        if scheme not in covered:       # the first scene it accepts
            scene = next((s for s in _options("scene") if fits(s, scheme)), None)
            if scene is not None:
                out += [("run", scene, scheme, reg) for reg in FEW_REGS]
    from taichi_sph2.regularizers import REGULARIZERS

    for dim in (2, 3):
        for reg in sorted(REGULARIZERS):
            out.append(("api", dim, reg))
    return out


def fits(scene: str, scheme: str) -> bool:
    """Whether ``scheme`` accepts ``scene`` (its ``check``, before any work)."""
    from helpers import compose_cfg

    from taichi_sph2.config.build import build_spec

    try:
        build_spec(compose_cfg([f"scene={scene}", f"scheme={scheme}", "debug=tiny"]))
    except ValueError:
        return False
    return True


def case_id(case) -> str:
    return "__".join(map(str, case[1:])) if case[0] == "run" else f"api{case[1]}d__{case[2]}"


def path_of(case) -> Path:
    return GOLDEN / (case_id(case) + (".csv" if case[0] == "run" else ".npz"))


def tolerance(case) -> str:
    """``"roundoff"`` or ``"solver"`` (tests/tolerances.py says what each allows)."""
    return "solver" if case[0] == "run" and case[2] in SOLVER_TOLERANCE_SCHEMES else "roundoff"


def run_metrics(scene: str, scheme: str, reg: str) -> pd.DataFrame:
    """metrics.csv of a debug=tiny run, without the timing columns."""
    from helpers import run_job

    with tempfile.TemporaryDirectory() as d:
        result, m = run_job(Path(d) / "run", [f"scene={scene}", f"scheme={scheme}",
                                              f"regularizer={reg}", "debug=tiny"])
    assert result["status"] == "ok", (scene, scheme, reg, result["info"])
    return m[[c for c in m.columns if not c.startswith("wall_")]]


def layout(dim: int):
    """A seeded disordered periodic lattice (eps = 0.3 dx), two smooth fields; under
    ``SPH2_TEST_NUDGE`` (tests/helpers.py) the positions get that seeded jitter on top."""
    from helpers import nudge

    n = 12 if dim == 2 else 7
    dx = 1.0 / n
    g = (np.indices((n,) * dim).reshape(dim, -1).T + 0.5) * dx
    rng = np.random.default_rng(2026)
    x = (g + rng.uniform(-0.3, 0.3, g.shape) * dx) % 1.0
    if nudge():
        from taichi_sph2.scenes.base import jittered

        x = jittered(x, nudge(), dx, 0) % 1.0
    k = 2 * np.pi
    f = np.stack([np.sin(k * x[:, 0]) * np.cos(k * x[:, 1]),
                  np.cos(k * x[:, 0]) + x[:, -1] ** 2], axis=1)
    return x, f, np.full(len(x), dx ** dim), 1.2 * dx, [1.0] * dim


def api_outputs(dim: int, reg: str) -> dict:
    from taichi_sph2 import evaluate_operators

    x, f, V, h, box = layout(dim)
    res = evaluate_operators(x, f, V, h, box=box, regularizer=reg, kappa=True)
    return {k: np.asarray(getattr(res, k)) for k in FIELDS}


def outputs(case):
    return run_metrics(*case[1:]) if case[0] == "run" else api_outputs(*case[1:])


def mismatches(case, data) -> list[str]:
    """What tests/test_golden.py fails on: the columns (fields) of ``data`` that are not
    within the case's tolerance of its file (tests/tolerances.py), each with the largest
    difference. Every comparison is normwise: relative to the column's (field's) largest
    value. A ``roundoff`` case compares every metrics column at GOLDEN_REL (a residual at
    GOLDEN_RESIDUAL_REL), a ``solver`` case at GOLDEN_SOLVER_REL without the solvers' own
    reports (iterations, residuals, refactor flags) but with their convergence flags, and an
    ``api`` case every field at GOLDEN_REL; on a nudged layout (SPH2_TEST_NUDGE) every case
    is compared as a solver case at GOLDEN_NUDGE_REL."""
    import io

    from helpers import nudge
    from tolerances import (GOLDEN_ABS, GOLDEN_NUDGE_REL, GOLDEN_REL, GOLDEN_RESIDUAL_REL,
                            GOLDEN_SOLVER_REL, NUDGE_UNDETERMINED)

    p = path_of(case)
    if not p.exists():
        return [f"{p.name} is missing: python scripts/make_golden.py --add"]
    nudged = nudge() > 0   # another layout (tests/helpers.py): normwise, at the nudge's bar
    solver = tolerance(case) == "solver" or nudged
    rel = GOLDEN_NUDGE_REL if nudged else GOLDEN_SOLVER_REL if solver else GOLDEN_REL
    out = []

    def close(name, got, ref, rtol, atol):
        got, ref = np.asarray(got, dtype=float), np.asarray(ref, dtype=float)
        if got.shape != ref.shape:
            out.append(f"{name}: shape {got.shape}, the golden file has {ref.shape}")
        elif not np.allclose(got, ref, rtol=rtol, atol=atol, equal_nan=True):
            d = np.abs(got - ref)
            out.append(f"{name}: max |diff| {np.nanmax(d):.3g} (rtol {rtol:g}, atol {atol:.3g})")

    if case[0] == "api":
        ref = np.load(p)
        for k in FIELDS:   # atol: the last bits of the field's largest entries (tolerances)
            atol = max(GOLDEN_ABS, rel * float(np.nanmax(np.abs(ref[k]), initial=0.0)))
            close(k, data[k], ref[k], rel, atol)
        return out
    ref = pd.read_csv(p)
    got = pd.read_csv(io.StringIO(data.to_csv(index=False)))
    if solver:   # records new since the files of the code before issue #28: the factor
        # preconditioners' refactor flags and the count of grown GMLS supports (zero here)
        if "gmls_grown" in got and not (got["gmls_grown"] == 0).all():
            out.append("gmls_grown: a GMLS support grew (none does in these runs)")
        got = got[[c for c in got.columns if not (c.endswith("_refactored") or c == "gmls_grown")]]
    if list(got.columns) != list(ref.columns):
        return out + [f"columns {list(got.columns)}, the golden file has {list(ref.columns)}"]
    if len(got) != len(ref):
        return out + [f"{len(got)} rows, the golden file has {len(ref)}"]
    if nudged:   # values a lattice leaves to round-off (tolerances.NUDGE_UNDETERMINED)
        for reg, cols, t in NUDGE_UNDETERMINED:
            if case[3] == reg:   # those entries only: NaN on both sides (compared equal)
                ref, got = ref.copy(), got.copy()
                ref.loc[ref["t"] == t, list(cols)] = np.nan
                got.loc[got["t"] == t, list(cols)] = np.nan
    for c in ref.columns:
        if solver and c.endswith(("_iterations", "_residual", "_refactored")):
            continue   # another path's reports (tolerances.GOLDEN_SOLVER_REL)
        if ref[c].dtype.kind in "fi":   # normwise: to the column's largest value
            rtol = max(rel, GOLDEN_RESIDUAL_REL) if c.endswith("_residual") else rel
            atol = max(GOLDEN_ABS, rtol * float(np.nanmax(np.abs(ref[c]), initial=0.0)))
            close(c, got[c], ref[c], rtol, atol)
        elif got[c].tolist() != ref[c].tolist():
            out.append(f"{c}: {got[c].tolist()} against {ref[c].tolist()}")
    return out


def deviations(case, data) -> dict:
    """For each column (field): the largest elementwise relative difference from the file
    (floor 1e-300) and the largest difference relative to the column's largest value."""
    import io

    p = path_of(case)
    if case[0] == "api":
        ref, got, names = np.load(p), data, FIELDS
    else:
        ref = pd.read_csv(p)
        got = pd.read_csv(io.StringIO(data.to_csv(index=False)))
        names = [c for c in ref.columns if c in got and ref[c].dtype.kind in "fi"
                 and got[c].dtype.kind in "fi"]
        if len(got) != len(ref):
            return {"rows": [float("inf"), float("inf")]}
    out = {}
    for k in names:
        x, y = np.asarray(got[k], dtype=float), np.asarray(ref[k], dtype=float)
        if x.shape != y.shape:
            out[k] = [float("inf"), float("inf")]
            continue
        d = np.nan_to_num(np.abs(x - y), nan=0.0)
        scale = float(np.nanmax(np.abs(y), initial=0.0))
        out[k] = [float(np.max(d / np.maximum(np.abs(y), 1e-300), initial=0.0)),
                  float(np.max(d, initial=0.0) / scale) if scale > 0 else float(d.max(initial=0.0))]
    return out


def write(case, data) -> None:
    p = path_of(case)
    if case[0] == "run":
        data.to_csv(p, index=False)
    else:
        np.savez_compressed(p, **data)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                            capture_output=True, text=True).stdout.strip()
    src = GOLDEN / "SOURCE"
    lines = [ln for ln in (src.read_text().splitlines() if src.exists() else [])
             if ln and not ln.startswith(p.name + " ")]
    src.write_text("\n".join(sorted(lines + [f"{p.name} written at {commit}"])) + "\n")


def differences(case, data) -> str:
    """'' if ``data`` equals the case's file bit for bit, else the columns or fields that
    differ (with the largest relative difference, :func:`deviations`)."""
    p = path_of(case)
    if case[0] == "run" and data.to_csv(index=False) == p.read_text():
        return ""
    dev = deviations(case, data)
    if "rows" in dev:
        return "another number of rows than the golden file"
    out = [f"{k} ({e:.1e})" for k, (e, _) in dev.items() if e > 0]
    if case[0] == "api":
        ref = np.load(p)   # bit for bit, NaNs alike (a NaN's deviation is 0)
        out += [k for k in FIELDS if k not in dev or (dev[k][0] == 0 and not np.array_equal(
            data[k], ref[k], equal_nan=True))]
        return ", ".join(out)
    return ", ".join(out) or "text only"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="compare, write nothing")
    ap.add_argument("--list", action="store_true", help="every case and its file")
    ap.add_argument("--add", action="store_true", help="write the cases that have no file")
    ap.add_argument("--case", action="append", default=[],
                    help="(re)write the cases whose id matches this pattern (repeatable)")
    ap.add_argument("--deviations", metavar="FILE",
                    help="write nothing to tests/golden/; FILE (JSON) gets each case's "
                         "deviations from its file and its mismatches at the test's tolerance")
    ap.add_argument("--only", action="append", default=[],
                    help="with --deviations: only the cases whose id matches (repeatable)")
    args = ap.parse_args(argv)
    if not (args.check or args.list or args.add or args.case or args.deviations):
        ap.error("say what to do: --check, --list, --add, --case PATTERN or --deviations FILE")
    from taichi_sph2 import runtime

    runtime.init(arch="cpu", precision="f64")
    if args.deviations:
        import json

        report = {}
        for case in cases():
            cid = case_id(case)
            if args.only and not any(fnmatch.fnmatch(cid, pat) for pat in args.only):
                continue
            try:
                data = outputs(case)
            except AssertionError as exc:   # a run that did not end ok
                report[cid] = {"tolerance": tolerance(case), "mismatches": [str(exc)],
                               "deviations": {}}
                continue
            report[cid] = {"tolerance": tolerance(case), "mismatches": mismatches(case, data),
                           "deviations": deviations(case, data)}
            print(f"{'ok      ' if not report[cid]['mismatches'] else 'MISMATCH'} {cid}",
                  flush=True)
        Path(args.deviations).write_text(json.dumps(report, indent=1))
        return 1 if any(r["mismatches"] for r in report.values()) else 0
    GOLDEN.mkdir(parents=True, exist_ok=True)
    bad = 0
    for case in cases():
        p, cid = path_of(case), case_id(case)
        if args.list:
            print(f"{'have   ' if p.exists() else 'MISSING'} {p.name} ({tolerance(case)})")
            continue
        chosen = any(fnmatch.fnmatch(cid, pat) for pat in args.case)
        if chosen or (args.add and not p.exists()):
            write(case, outputs(case))
            print(f"wrote     {p.name}")
        elif args.check:
            if not p.exists():
                bad += 1
                print(f"MISSING   {p.name}")
                continue
            note = differences(case, outputs(case))
            bad += bool(note)
            print(f"{'DIFFERS  ' if note else 'identical'} {p.name}{': ' + note if note else ''}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
