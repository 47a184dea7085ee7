"""``python -m analysis report DIR... [-o OUT] [--t-fields 0.29] [--t-cost T] [--error E]``"""

import argparse
import sys

from analysis.report import build_report


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m analysis")
    sub = ap.add_subparsers(dest="cmd", required=True)
    rep = sub.add_parser("report", help="collect runs and write tables, figures and report.md")
    rep.add_argument("dirs", nargs="+")
    rep.add_argument("-o", "--out", default=None, help="output folder (default: DIR/report)")
    rep.add_argument("--t-fields", type=float, default=0.29, help="time of Figs. 1-2")
    rep.add_argument("--t-cost", type=float, default=None, help="time of the cost figure")
    rep.add_argument("--error", default="err_grad_vx")
    args = ap.parse_args(argv)
    out = args.out or f"{args.dirs[0].rstrip('/')}/report"
    written = build_report(args.dirs, out, args.t_fields, args.t_cost, args.error)
    print(f"wrote {len(written['tables'])} tables and {len(written['figures'])} figures; "
          f"report: {written['report']}")


if __name__ == "__main__":
    sys.exit(main())
