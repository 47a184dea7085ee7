"""Reports across run directories: tidy tables (CSV), the paper's figures, accuracy against
cost and convergence. Reads run directories only (pandas, matplotlib, NumPy): it never imports
Taichi or the solver, so ``runs/`` copied back from a cluster can be reported on a laptop.

    python -m analysis report runs/paper_tgv/2026-... [-o report_dir]
"""

from .collect import collect
from .report import build_report

__all__ = ["build_report", "collect"]
