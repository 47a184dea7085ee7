"""``python -m analysis report DIR... [-o OUT] [--t-fields 0.29] [--t-cost T] [--error E]``
from a checkout, or ``taichi-sph2-report DIR... [options]`` after an install (the package
ships as ``taichi_sph2.analysis``)."""

import argparse
import sys

from .report import build_report


def _report_args(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("dirs", nargs="+", help="run or sweep directories (searched recursively)")
    ap.add_argument("-o", "--out", default=None, help="output folder (default: DIR/report)")
    ap.add_argument("--t-fields", type=float, default=0.29, help="time of Figs. 1-2 [s]")
    ap.add_argument("--t-cost", type=float, default=None, help="time of the cost figure [s]")
    ap.add_argument("--error", default="err_grad_vx", help="error of the cost figure")


def _report(args) -> None:
    out = args.out or f"{args.dirs[0].rstrip('/')}/report"
    written = build_report(args.dirs, out, args.t_fields, args.t_cost, args.error)
    print(f"wrote {len(written['tables'])} tables and {len(written['figures'])} figures; "
          f"report: {written['report']}")


def main(argv=None):
    """``python -m analysis report ...``."""
    ap = argparse.ArgumentParser(prog="python -m analysis")
    sub = ap.add_subparsers(dest="cmd", required=True)
    _report_args(sub.add_parser("report", help="collect runs and write tables, figures and report.md"))
    _report(ap.parse_args(argv))


def report(argv=None):
    """Console script ``taichi-sph2-report DIR...`` (the ``report`` command without its name)."""
    ap = argparse.ArgumentParser(prog="taichi-sph2-report",
                                 description="Collect runs and write tables, figures and report.md")
    _report_args(ap)
    _report(ap.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
