"""Numbers unchanged by refactoring: every case of scripts/make_golden.py (each scene with its
default scheme, the Taylor-Green scene with every dynamic scheme, a set of regularizers per
case, debug=tiny runs, every metrics column but timing; every output of
``evaluate_operators`` in 2D and 3D) against its file in tests/golden/ (tests/golden/SOURCE
says at which commit each was written). The cases are derived from conf/, so a new scene or
scheme without a golden file fails here until ``make_golden.py --add`` writes it. The default
tier checks one case per scene and scheme and two API cases; the slow tier checks all."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import make_golden as G  # noqa: E402

ALL = G.cases()


def _default_tier(cases):
    """The first case of each (scene, scheme) pair (regularizers of different families across
    scenes) and two API cases (the 3D one with kernels the stability suite compiles anyway)."""
    seen, out = set(), set()
    order = {"static_disorder": "adaptive_paper", "taylor_green_kinematic": "kalman_ungated",
             "taylor_green_shifted": "none"}
    for c in cases:
        if c[0] == "run" and (c[1], c[2]) not in seen and c[3] == order.get(c[1], c[3]):
            seen.add((c[1], c[2]))
            out.add(c)
    return out | {("api", 2, "evidence_pooled"), ("api", 3, "adaptive")}


DEFAULT = _default_tier(ALL)
CASES = [c if c in DEFAULT else pytest.param(c, marks=pytest.mark.slow) for c in ALL]


def test_every_scene_and_every_scheme_has_golden_cases():
    """Nothing is silently unguarded: each scene option and each scheme preset appears in a
    case (the cavity's walls scheme through the cavity), and every case has its file."""
    scenes = {c[1] for c in ALL if c[0] == "run"}
    schemes = {c[2] for c in ALL if c[0] == "run"}
    assert scenes == set(G._options("scene"))
    assert schemes == set(G._options("scheme"))
    missing = [G.path_of(c).name for c in ALL if not G.path_of(c).exists()]
    assert not missing, f"no golden file: {missing}; run python scripts/make_golden.py --add"


@pytest.mark.parametrize("case", CASES, ids=G.case_id)
def test_numbers_match_the_golden_outputs(case):
    """Each case within its tolerance of its file (the rule: make_golden.mismatches, which
    scripts/machine_variants.py applies to the same cases on other SIMD paths, threads and
    a nudged layout)."""
    bad = G.mismatches(case, G.outputs(case))
    assert not bad, "; ".join(bad)
