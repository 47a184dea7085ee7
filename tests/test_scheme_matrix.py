"""Every scheme preset on every scene (issue #42): each pair either runs, or is refused before
any work by the config build (exit 2, one line) with a message that names what the user can
type. A crash (a run that ends ``failed``: an exception inside the step) fails here.

The default tier checks the probe's pairs (the config build only); the slow tier every
refusal, the command line for the pair that used to crash, and every accepted pair at
debug=tiny."""

import re
from pathlib import Path

import pytest

CONF = Path(__file__).resolve().parents[1] / "conf"
SCENES = sorted(p.stem for p in (CONF / "scene").glob("*.yaml"))
SCHEMES = sorted(p.stem for p in (CONF / "scheme").glob("*.yaml"))

#: pairs that run and break down at debug=tiny, each for its documented reason: the paper's
#: scheme (the SPH(2) full inverse in the pressure path) on the drop's free surface, whose
#: one-sided moment matrices it cannot invert (docs/free_surface.md §6: the free-surface
#: presets keep SPH(1) there, or regularize). A new pair here is a decision, not a default.
BREAKS_DOWN = {("elliptical_drop", "paper")}


def _verdict(scene, scheme):
    """``None`` if the config build accepts the pair, else its refusal's message."""
    from helpers import compose_cfg

    from taichi_sph2.config.build import build_spec

    try:
        build_spec(compose_cfg([f"scene={scene}", f"scheme={scheme}", "debug=tiny"]))
    except ValueError as exc:
        return str(exc)
    return None


def _named_options(msg):
    """``(group, option)`` for every ``group=option`` a message names, where ``group`` is a
    config group (``scheme``, ``scene``, ``scheme/projection``, ...): ``scheme/projection=a or
    b`` names both."""
    out = []
    for m in re.finditer(r"(?<![\w.])((?:scheme|scene)(?:/\w+)?)=(\w+(?: or (?!(?:scheme|scene)\b)\w+)*)", msg):
        out += [(m.group(1), opt) for opt in m.group(2).split(" or ")]
    return out


def _refusals():
    return {(sc, sh): v for sc in SCENES for sh in SCHEMES
            if (v := _verdict(sc, sh)) is not None}


@pytest.mark.slow   # about 90 config builds: 30-45 s
def test_every_refusal_is_one_line_naming_the_chosen_scheme_and_real_options():
    """A refusal names the scheme the user chose (``scheme=<preset>``), and every option it
    names (``scheme/projection=orthogonal``, ``scene=taylor_green``) is a file of conf/:
    never an effect's internal name (``orthogonal_projection``, ``shifting``)."""
    refusals = _refusals()
    assert refusals, "no pair is refused: the matrix lost its scenes or schemes"
    for (scene, scheme), msg in refusals.items():
        assert "\n" not in msg, (scene, scheme, msg)
        assert f"scheme={scheme}" in msg, (scene, scheme, msg)
        for group, opt in _named_options(msg):
            assert (CONF / group / f"{opt}.yaml").exists(), (scene, scheme, group, opt, msg)


@pytest.mark.parametrize("scene,scheme,needle", [
    ("dam_break", "static", "exact velocity"),          # crashed with an AttributeError
    ("cavity", "static", "exact velocity"),
    ("cavity", "accurate", "scheme/projection=orthogonal_gmls"),   # named the effect before
    ("dam_break", "shifted", "scheme/shifting=ps_a "),
    ("taylor_green", "free_surface_impact", "clip_pressure"),
])
def test_the_probes_pairs_are_refused_with_their_reason(scene, scheme, needle):
    msg = _verdict(scene, scheme)
    assert msg is not None and needle in msg, msg


@pytest.mark.slow   # a CLI run: the refusal itself is in the default tier (above)
def test_static_on_the_dam_break_is_one_line_and_exit_2(tmp_path):
    """The probe's crash, through the command line: exit 2, one line, nothing written."""
    from test_cli_errors import _cli, _one_error_line

    line = _one_error_line(_cli(["debug=tiny", "scene=dam_break", "scheme=static"], tmp_path))
    assert "scheme=static" in line and "exact velocity" in line, line
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_every_accepted_pair_runs_at_debug_tiny(tmp_path):
    """Every pair the build accepts runs ``ok`` at debug=tiny (or breaks down, ``diverged``,
    where BREAKS_DOWN says why); none ends ``failed`` (a crash)."""
    from helpers import run_job

    refusals = _refusals()
    seen = {}
    for scene in SCENES:
        for scheme in SCHEMES:
            if (scene, scheme) in refusals:
                continue
            res, _ = run_job(tmp_path / f"{scene}__{scheme}",
                             [f"scene={scene}", f"scheme={scheme}", "debug=tiny"])
            seen[(scene, scheme)] = (res["status"], res.get("info", {}).get("reason"))
    bad = {k: v for k, v in seen.items()
           if v[0] != ("diverged" if k in BREAKS_DOWN else "ok")}
    assert not bad, bad
