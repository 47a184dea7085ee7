"""The goldens hold on other machines (issue #37): the default tier's golden cases rerun with
NumPy's other SIMD paths, one Taichi/BLAS thread and a layout nudged by 1e-12 dx, each in its
own process (scripts/machine_variants.py), within the tolerances of tests/tolerances.py. The
whole set of cases under every variant: ``python scripts/machine_variants.py goldens``."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import machine_variants as MV  # noqa: E402
import make_golden as G  # noqa: E402


@pytest.mark.slow
@pytest.mark.parametrize("variant", ["avx2", "x86_v2", "threads1", "nudge"])
def test_default_goldens_hold_under_a_machine_variant(variant, tmp_path, capsys):
    from test_golden import DEFAULT

    only = [a for c in sorted(DEFAULT, key=G.case_id) for a in ("--only", G.case_id(c))]
    code = MV.main(["goldens", "--variant", variant, "--out", str(tmp_path), *only])
    out = capsys.readouterr().out
    assert code == 0, out
    assert f"{len(DEFAULT)} of {len(DEFAULT)} cases within their tolerance" in out, out
