"""Every command-line error is one ``error: ...`` line on stderr and exit 2, with nothing
written (README, "Exit codes"; taichi_sph2/__main__.py): Hydra's own composition errors (a
key without ``+``, a wrong type, an unknown group option, a bad override, a bad flag) as much
as ours, and a run directory that cannot be written. ``--help`` and ``--cfg`` are untouched."""

import ctypes
import os
import subprocess
import sys

import pytest
import yaml


def _cli(args, cwd, preexec_fn=None):
    env = {**os.environ, "TI_SKIP_VERSION_CHECK": "ON", "ENABLE_TAICHI_HEADER_PRINT": "0"}
    env.pop("HYDRA_FULL_ERROR", None)  # Hydra would print its whole traceback
    return subprocess.run([sys.executable, "-m", "taichi_sph2", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=600, preexec_fn=preexec_fn)


def _one_error_line(out) -> str:
    lines = out.stderr.splitlines()
    assert out.returncode == 2, out.stderr[-3000:]
    assert len(lines) == 1 and lines[0].startswith("error: "), out.stderr[-3000:]
    assert "base_" not in lines[0] and "object_type" not in lines[0], lines[0]
    assert "Traceback" not in out.stdout + out.stderr
    return lines[0]


@pytest.mark.parametrize("args,names", [
    (["foo=1"], "foo"),                       # a new key without `+`
    (["scene.dx=abc"], "scene.dx"),           # a wrong type
    (["kernel=bogus"], "kernel"),             # an unknown group option
    (["experiment=nope"], "experiment"),
    (["scene.dx=["], "["),                    # not an override (Hydra's grammar)
    (["--cfg=bogus"], "--cfg"),               # one of Hydra's flags, wrongly
    (["-m", "scene.dx=0.1,abc"], "scene.dx"),  # a sweep's job (Hydra checks them all first)
])
def test_hydra_errors_are_one_line_without_schema_names(tmp_path, args, names):
    """Hydra prints 5-25 lines for these (with its ``base_*`` schema options, the config search
    path and a hint about HYDRA_FULL_ERROR) and exits 1; the CLI promises one line, exit 2, and
    nothing written (the default run and sweep directories are relative to the working
    directory; a sweep's multirun.yaml is written before Hydra checks the jobs)."""
    line = _one_error_line(_cli([*args[:-1], "debug=tiny", args[-1]], cwd=tmp_path))
    assert names in line, line
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("args,typed,means", [
    (["scene.dxx=0.1"], "scene.dxx", "did you mean scene.dx?"),
    pytest.param(["regulariser=adaptive"], "regulariser", "did you mean regularizer?",
                 marks=pytest.mark.slow),   # a CLI run each: the default tier keeps one
    pytest.param(["scheme.projection.rtoll=1"], "scheme.projection.rtoll",
                 "scheme.projection.rtol?", marks=pytest.mark.slow),
])
def test_a_misspelt_key_or_group_names_what_was_typed_and_the_way_out(tmp_path, args, typed,
                                                                      means):
    """Issue #41: Hydra answered "To append to your config use +scene.dxx=0.1 ... Key 'dxx'
    not in 'TaylorGreenConf'": advice that adds a key no code reads, an internal class name,
    no valid keys. Now: what was typed, the node's options (or the groups), the closest one."""
    line = _one_error_line(_cli([*args, "debug=tiny"], cwd=tmp_path))
    assert typed in line and means in line, line
    assert "+" not in line and "Conf'" not in line and "To append" not in line, line
    assert list(tmp_path.iterdir()) == []


def test_an_unknown_option_lists_the_real_options(tmp_path):
    """The one line of an unknown group option still says what is allowed (the options of the
    group, without the schema's ``base_kernel``)."""
    line = _one_error_line(_cli(["kernel=bogus"], cwd=tmp_path))
    assert "wendland_c2" in line and "cubic_spline" in line, line


@pytest.mark.slow   # default tier under 3 min on the 2-core machine (tiering of 2026-12-22)
def test_help_and_cfg_are_untouched(tmp_path):
    """The capture of Hydra's stderr ends before anything is printed on success: ``--help``
    and ``--cfg job`` print on stdout as Hydra does, exit 0 and write nothing."""
    out = _cli(["--help"], cwd=tmp_path)
    assert out.returncode == 0 and out.stderr == "", out.stderr
    assert "== Groups (group=option) ==" in out.stdout and "Examples:" in out.stdout
    out = _cli(["debug=tiny", "--cfg", "job"], cwd=tmp_path)
    assert out.returncode == 0 and out.stderr == "", out.stderr
    cfg = yaml.safe_load(out.stdout)
    assert cfg["scene"]["dx"] == 0.125 and "hydra" not in cfg
    assert list(tmp_path.iterdir()) == []


# -- a run directory that cannot be written (checked before Hydra opens its log there) --------

def _as_a_user():
    """preexec_fn: a root child loses CAP_DAC_OVERRIDE and CAP_DAC_READ_SEARCH (dropped from
    its bounding set before ``exec``), so the kernel refuses it a read-only directory as it
    refuses any user; nothing changes for a non-root user."""
    if os.geteuid() != 0:
        return
    libc = ctypes.CDLL(None, use_errno=True)
    for cap in (1, 2):  # CAP_DAC_OVERRIDE, CAP_DAC_READ_SEARCH (linux/capability.h)
        if libc.prctl(24, cap, 0, 0, 0) != 0:  # PR_CAPBSET_DROP
            raise OSError(ctypes.get_errno(), "prctl(PR_CAPBSET_DROP)")


@pytest.fixture
def read_only(tmp_path):
    d = tmp_path / "ro"
    d.mkdir()
    d.chmod(0o555)
    probe = subprocess.run([sys.executable, "-c", f"open({str(d / 'x')!r}, 'w')"],
                           preexec_fn=_as_a_user, capture_output=True, text=True)
    if probe.returncode == 0:  # e.g. a root without CAP_SETPCAP: nothing refuses the write
        d.chmod(0o755)
        (d / "x").unlink()
        pytest.skip("this user can write a read-only directory")
    yield d
    d.chmod(0o755)


@pytest.mark.parametrize("where", ["itself", "inside"])
def test_read_only_run_dir_is_one_line_naming_it(tmp_path, read_only, where):
    """A read-only run directory (``itself``: Hydra's log file there cannot be opened, a
    32-line logging traceback) or one to be made inside a read-only directory (a mkdir
    traceback): one line naming ``hydra.run.dir``, the directory and the permission problem."""
    d = read_only if where == "itself" else read_only / "run"
    line = _one_error_line(_cli(["debug=tiny", f"hydra.run.dir={d}"], cwd=tmp_path,
                                preexec_fn=_as_a_user))
    assert f"hydra.run.dir={d}" in line and "Permission denied" in line, line
    assert list(read_only.iterdir()) == []


def test_run_dir_the_kernel_refuses_is_one_line(tmp_path):
    """``/proc`` takes no new directory (whoever asks): one line naming it, nothing written."""
    line = _one_error_line(_cli(["debug=tiny", "hydra.run.dir=/proc/x"], cwd=tmp_path))
    assert "hydra.run.dir=/proc/x" in line and "cannot write" in line, line
    assert list(tmp_path.iterdir()) == []


def test_output_format_of_another_type_is_one_line(tmp_path):
    """``output.format=5`` (not a name, not a list) was a TypeError traceback, exit 1, and a
    run directory left behind: now the config check names ``output.format`` and its allowed
    values. Needs config/build.py to hand the raw value to ``SnapshotWriter.check``."""
    line = _one_error_line(_cli(["debug=tiny", "output.format=5"], cwd=tmp_path))
    assert "output.format" in line and "vtu" in line, line
    assert list(tmp_path.iterdir()) == []
