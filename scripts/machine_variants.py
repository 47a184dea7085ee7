"""Do the goldens, the tests and the published claims hold on another machine? Run them here
under what differs between machines (issue #37): NumPy's SIMD paths, Taichi's and BLAS's
thread counts, and a nudge of the initial layout far below any physical scale.

    python scripts/machine_variants.py goldens                 # every golden case, every variant
    python scripts/machine_variants.py goldens --only 'dam_break__*' --variant avx2
    python scripts/machine_variants.py run -- python -m pytest -x -q   # any command, every variant
    python scripts/machine_variants.py list                    # the variants and their settings

``goldens`` runs ``scripts/make_golden.py --deviations`` once per variant (a fresh process:
NumPy reads ``NPY_DISABLE_CPU_FEATURES`` at import, Taichi ``TI_CPU_MAX_NUM_THREADS`` at
``ti.init``) and writes, per case and variant, the largest elementwise and normwise relative
difference from the golden file and whether tests/test_golden.py's rule
(make_golden.mismatches) admits it, to ``deviations.csv`` in ``--out`` (and every column's
deviations to ``deviations_<variant>.json``). It exits 1 if a case
fails its tolerance under any variant. ``run`` runs the command once per variant and exits 1
if any run fails.

The variants (``VARIANTS``): ``native`` (this machine as it is), ``avx2`` (NumPy without its
AVX-512 kernels: what a machine with AVX2 but no AVX-512 runs), ``x86_v2`` (NumPy at its
baseline, neither AVX2 nor AVX-512; ``NPY_DISABLE_CPU_FEATURES="X86_V3 X86_V4"`` alone leaves
NumPy 2.4's AVX512_ICL kernels on where the CPU has them, so they are named too), ``threads1``
and ``threads2`` (Taichi's CPU threads and BLAS's), ``nudge`` (``SPH2_TEST_NUDGE=1e-12``: every
test config gets ``scene.perturb=1e-12``, a seeded jitter of 1e-12 spacings, and the API
cases' layout the same, tests/helpers.py). The OpenBLAS variables a machine sets
(OPENBLAS_CORETYPE, OPENBLAS_L2_SIZE) are left as they are: they keep old OpenBLAS builds
from failing. On a machine without AVX-512 the native path is another one than here, which is
the point: run it there too.
"""

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

VARIANTS = {
    "native": {},
    "avx2": {"NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR"},
    "x86_v2": {"NPY_DISABLE_CPU_FEATURES": "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"},
    "threads1": {"TI_CPU_MAX_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
                 "OMP_NUM_THREADS": "1"},
    "threads2": {"TI_CPU_MAX_NUM_THREADS": "2", "OPENBLAS_NUM_THREADS": "2",
                 "OMP_NUM_THREADS": "2"},
    "nudge": {"SPH2_TEST_NUDGE": "1e-12"},
}


def environment(variant: str) -> dict:
    env = dict(os.environ)
    env.update(VARIANTS[variant])
    env.setdefault("TI_SKIP_VERSION_CHECK", "ON")
    env.setdefault("ENABLE_TAICHI_HEADER_PRINT", "0")
    return env


def _atomic_write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.NamedTemporaryFile("w", dir=path.parent, delete=False, suffix=".tmp") as f:
        f.write(text)
    os.replace(f.name, path)


def goldens(variants, only, out: Path) -> int:
    rows, failed = [], 0
    for v in variants:
        with tempfile.TemporaryDirectory() as d:
            js = Path(d) / "deviations.json"
            cmd = [sys.executable, str(ROOT / "scripts" / "make_golden.py"), "--deviations",
                   str(js)] + [a for pat in only for a in ("--only", pat)]
            t0 = time.perf_counter()
            proc = subprocess.run(cmd, cwd=ROOT, env=environment(v), capture_output=True,
                                  text=True)
            wall = time.perf_counter() - t0
            if not js.exists():
                print(f"{v}: make_golden.py failed (exit {proc.returncode})\n{proc.stderr[-3000:]}")
                failed += 1
                continue
            report = json.loads(js.read_text())
        _atomic_write(out / f"deviations_{v}.json", json.dumps(report, indent=1))
        bad = 0
        for cid, r in report.items():
            dev = r["deviations"]
            elem = max(dev.items(), key=lambda kv: kv[1][0], default=("-", [0.0, 0.0]))
            norm = max(dev.items(), key=lambda kv: kv[1][1], default=("-", [0.0, 0.0]))
            rows.append({"variant": v, "case": cid, "tolerance": r["tolerance"],
                         "passes": not r["mismatches"],
                         "worst_elementwise": f"{elem[1][0]:.3g}", "column_elementwise": elem[0],
                         "worst_normwise": f"{norm[1][1]:.3g}", "column_normwise": norm[0],
                         "mismatches": "; ".join(r["mismatches"])})
            bad += bool(r["mismatches"])
        failed += bad
        print(f"{v}: {len(report) - bad} of {len(report)} cases within their tolerance "
              f"({wall:.0f} s)", flush=True)
        for cid, r in report.items():
            if r["mismatches"]:
                print(f"  {cid}: {'; '.join(r['mismatches'])[:300]}")
    if rows:
        import io

        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
        _atomic_write(out / "deviations.csv", buf.getvalue())
        print(f"wrote {out / 'deviations.csv'}")
    return 1 if failed else 0


def run(variants, command) -> int:
    if not command:
        print("run: give the command after --", file=sys.stderr)
        return 2
    codes = {}
    for v in variants:
        t0 = time.perf_counter()
        codes[v] = subprocess.run(command, cwd=ROOT, env=environment(v)).returncode
        print(f"== {v}: exit {codes[v]} ({time.perf_counter() - t0:.0f} s)", flush=True)
    print(" ".join(f"{v}={c}" for v, c in codes.items()))
    return 1 if any(codes.values()) else 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("mode", choices=("goldens", "run", "list"))
    ap.add_argument("--variant", action="append", choices=sorted(VARIANTS),
                    help="only this variant (repeatable; default: all)")
    ap.add_argument("--only", action="append", default=[],
                    help="goldens: only the case ids matching this pattern (repeatable)")
    ap.add_argument("--out", type=Path, default=None,
                    help="goldens: the folder of deviations.csv (default: "
                         "runs/machine_variants/<date>_<time>)")
    argv = list(sys.argv[1:] if argv is None else argv)
    command = argv[argv.index("--") + 1:] if "--" in argv else []
    args = ap.parse_args(argv[:argv.index("--")] if "--" in argv else argv)
    variants = args.variant or list(VARIANTS)
    if args.mode == "list":
        for v, env in VARIANTS.items():
            print(f"{v:9s} {' '.join(f'{k}={val!r}' for k, val in env.items()) or '(as it is)'}")
        return 0
    if args.mode == "goldens":
        out = args.out or ROOT / "runs" / "machine_variants" / time.strftime("%Y-%m-%d_%H-%M-%S")
        return goldens(variants, args.only, out)
    return run(variants, command)


if __name__ == "__main__":
    sys.exit(main())
