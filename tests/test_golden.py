"""Numbers unchanged by refactoring: every scene with every regularizer (debug=tiny runs, all
metrics columns but timing) and every output of ``evaluate_operators`` in 2D and 3D against the
golden outputs written by ``scripts/make_golden.py`` (tests/golden/SOURCE names the commit).
The default tier checks one case per scene and two API cases (the 3D one with kernels the
stability suite compiles anyway; the 3D Kalman kernels alone cost ~30 s of cold compile);
the slow tier checks all."""

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tolerances import GOLDEN_ABS, GOLDEN_REL, GOLDEN_RESIDUAL_REL

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import make_golden as G  # noqa: E402

DEFAULT = {("run", "static_disorder", "adaptive_paper"), ("run", "taylor_green", "adaptive"),
           ("run", "taylor_green_kinematic", "kalman_ungated"),
           ("run", "taylor_green_shifted", "fixed"), ("api", 2, "evidence_pooled"),
           ("api", 3, "adaptive_paper")}
CASES = [c if c in DEFAULT else pytest.param(*c, marks=pytest.mark.slow) for c in G.cases()]


@pytest.mark.parametrize("kind,a,b", CASES)
def test_numbers_match_the_golden_outputs(tmp_path, kind, a, b):
    path = G.path_of(kind, a, b)
    if kind == "run":
        ref = pd.read_csv(path)
        got = pd.read_csv(pd.io.common.StringIO(G.run_metrics(a, b).to_csv(index=False)))
        assert list(got.columns) == list(ref.columns)
        assert len(got) == len(ref)
        for c in ref.columns:
            if ref[c].dtype.kind in "fi":
                rtol = GOLDEN_RESIDUAL_REL if c.endswith("_residual") else GOLDEN_REL
                np.testing.assert_allclose(got[c], ref[c], rtol=rtol, atol=GOLDEN_ABS, err_msg=c)
            else:
                assert got[c].tolist() == ref[c].tolist(), c
    else:
        ref = np.load(path)
        got = G.api_outputs(a, b)
        for k in G.FIELDS:   # atol: the last bits of the field's largest entries (tolerances)
            atol = max(GOLDEN_ABS, GOLDEN_REL * float(np.nanmax(np.abs(ref[k]), initial=0.0)))
            np.testing.assert_allclose(got[k], ref[k], rtol=GOLDEN_REL, atol=atol, err_msg=k)
