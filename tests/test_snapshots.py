"""Particle snapshots for ParaView (taichi_sph2.io.snapshots, docs/metrics.md "Snapshots"):
written files read back with meshio; the .pvd lists every complete .vtu in time order."""

import sys
import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest

from taichi_sph2.io.snapshots import SnapshotWriter

N = 60
TIMES = [(0.0, 0), (0.125, 25), (0.25, 50)]


@pytest.fixture(autouse=True)
def _cwd(tmp_path, monkeypatch):
    """A writer that put files into the cwd (meshio's default for the .h5) leaves no litter."""
    monkeypatch.chdir(tmp_path)


def _arrays(rng, dim, t):
    return {"x": rng.random((N, dim)), "ids": rng.permutation(N).astype(np.int64),
            "u": rng.standard_normal((N, dim)), "p": rng.standard_normal(N),
            "lam": rng.random(N).astype(np.float32), "flags": rng.random(N) > 0.5,
            "kind": rng.integers(0, 3, N).astype(np.int32), "e_lap_vx": rng.random((N, 5)),
            "t": np.float64(t), "other": rng.random(N + 1)}  # the last two are not point data


def _pvd(path):
    ds = ET.parse(path).getroot().find("Collection").findall("DataSet")
    return [(float(d.get("timestep")), d.get("file")) for d in ds]


def _pad(a):
    return np.column_stack([a, np.zeros(len(a))]) if a.ndim == 2 and a.shape[1] == 2 else a


@pytest.mark.parametrize("dim", [2, 3])
def test_vtu_series_reads_back(tmp_path, dim):
    rng = np.random.default_rng(dim)
    w = SnapshotWriter(tmp_path, ["npz", "vtu"], dim)
    written = []
    for k, (t, step) in enumerate(TIMES):
        a = _arrays(rng, dim, t)
        paths = w.write(t, step, a)
        assert all(p.exists() for p in paths)
        pvd = tmp_path / "snapshots" / "particles.pvd"
        entries = _pvd(pvd)  # rewritten after every write: a killed run lists what it has
        assert [e[0] for e in entries] == [tt for tt, _ in TIMES[:k + 1]]
        m = meshio.read(pvd.parent / entries[-1][1])
        assert m.points.shape == (N, 3)
        np.testing.assert_array_equal(m.points, _pad(a["x"]))
        assert [(c.type, len(c.data)) for c in m.cells] == [("vertex", N)]
        assert set(m.point_data) == {"ids", "u", "p", "lam", "flags", "kind", "e_lap_vx"}
        for name, got in m.point_data.items():
            want = a[name].astype(np.uint8) if name == "flags" else _pad(a[name])
            assert got.dtype == want.dtype, name
            np.testing.assert_array_equal(got, want, err_msg=name)
        written.append(entries[-1][1])
    w.close()
    assert len(set(written)) == 3
    assert not list(tmp_path.rglob("*.tmp"))


def test_2d_points_and_vectors_padded(tmp_path):
    x = np.array([[0.1, 0.2], [0.3, 0.4]])
    SnapshotWriter(tmp_path, ["vtu"], 2).write(0.5, 7, {"x": x, "ids": np.arange(2),
                                                        "u": np.array([[1.0, 2.0], [3.0, 4.0]])})
    m = meshio.read(tmp_path / "snapshots" / "vtu" / "particles_000007.vtu")
    np.testing.assert_array_equal(m.points, [[0.1, 0.2, 0.0], [0.3, 0.4, 0.0]])
    np.testing.assert_array_equal(m.point_data["u"], [[1.0, 2.0, 0.0], [3.0, 4.0, 0.0]])


def test_resume_drops_replayed_entries(tmp_path):
    rng = np.random.default_rng(0)
    w = SnapshotWriter(tmp_path, ["vtu"], 2)
    for t, step in [(0.0, 0), (0.1, 10), (0.2, 20), (0.3, 30)]:
        w.write(t, step, _arrays(rng, 2, t))
    w.close()
    with pytest.raises(FileExistsError):  # a fresh writer never takes over a series
        SnapshotWriter(tmp_path, ["vtu"], 2)
    w = SnapshotWriter(tmp_path, ["vtu"], 2, resume=True)
    pvd = tmp_path / "snapshots" / "particles.pvd"
    assert len(_pvd(pvd)) == 4  # untouched until the restarted run writes
    a = _arrays(rng, 2, 0.2)
    w.write(0.2, 20, a)
    assert _pvd(pvd) == [(0.0, "vtu/particles_000000.vtu"), (0.1, "vtu/particles_000010.vtu"),
                         (0.2, "vtu/particles_000020.vtu")]
    m = meshio.read(pvd.parent / "vtu" / "particles_000020.vtu")
    np.testing.assert_array_equal(m.point_data["p"], a["p"])  # the replayed step
    assert (pvd.parent / "vtu" / "particles_000030.vtu").exists()  # nothing deleted


def test_check_rejects_unknown_format():
    SnapshotWriter.check(["npz", "vtu"])
    SnapshotWriter.check("npz")
    with pytest.raises(ValueError, match=r"output\.format.*'npz', 'vtu', 'xdmf'"):
        SnapshotWriter.check(["npz", "vtk"])
    with pytest.raises(ValueError, match=r"output\.format"):
        SnapshotWriter("unused", ["parquet"], 2)


def test_xdmf_without_h5py_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "h5py", None)  # import h5py -> ImportError
    with pytest.raises(ValueError, match=r"output\.format=xdmf.*pip install h5py"):
        SnapshotWriter(tmp_path, ["xdmf"], 3)
    assert not (tmp_path / "snapshots").exists()


def _xdmf_geometry(path, k):
    """Positions of time k, read from the XDMF file and its .h5 (meshio reads one mesh)."""
    import h5py

    grid = ET.parse(path).getroot().find("Domain/Grid").findall("Grid")[k]
    fname, key = grid.find("Geometry/DataItem").text.strip().split(":")
    with h5py.File(path.parent / fname, "r") as f:
        return f[key][()]


@pytest.mark.parametrize("dim", [2, 3])
def test_xdmf_series_reads_back(tmp_path, dim):
    pytest.importorskip("h5py")  # cwd is tmp_path: the .h5 goes beside the .xdmf, not there
    run = tmp_path / "run"
    rng = np.random.default_rng(dim)
    w = SnapshotWriter(run, ["xdmf"], dim)
    data = [_arrays(rng, dim, t) for t, _ in TIMES]
    for (t, step), a in zip(TIMES, data):
        w.write(t, step, a)
    w.close()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]
    xdmf = run / "snapshots" / "particles.xdmf"
    with meshio.xdmf.TimeSeriesReader(xdmf) as r:
        _, cells = r.read_points_cells()
        assert [(c.type, len(c.data)) for c in cells] == [("vertex", N)]
        assert r.num_steps == 3
        for k, ((t, _), a) in enumerate(zip(TIMES, data)):
            tk, pd, _ = r.read_data(k)
            assert tk == t
            np.testing.assert_array_equal(_xdmf_geometry(xdmf, k), _pad(a["x"]))
            np.testing.assert_array_equal(pd["u"], _pad(a["u"]))
            np.testing.assert_array_equal(pd["p"], a["p"])
            np.testing.assert_array_equal(pd["flags"], a["flags"].astype(np.uint8))
            np.testing.assert_array_equal(pd["ids"], a["ids"])
            for i in range(5):  # XDMF has no 5-component attribute: one scalar each
                np.testing.assert_array_equal(pd[f"e_lap_vx_{i}"], a["e_lap_vx"][:, i])
            assert "t" not in pd and "other" not in pd


def test_xdmf_resume_drops_replayed_times(tmp_path):
    pytest.importorskip("h5py")
    rng = np.random.default_rng(1)
    with SnapshotWriter(tmp_path, ["xdmf", "vtu"], 2) as w:
        for t, step in TIMES:
            w.write(t, step, _arrays(rng, 2, t))
    a = _arrays(rng, 2, 0.125)
    with SnapshotWriter(tmp_path, ["xdmf", "vtu"], 2, resume=True) as w:
        w.write(0.125, 25, a)
    xdmf = tmp_path / "snapshots" / "particles.xdmf"
    with meshio.xdmf.TimeSeriesReader(xdmf) as r:
        r.read_points_cells()
        assert [r.read_data(k)[0] for k in range(r.num_steps)] == [0.0, 0.125]
        np.testing.assert_array_equal(r.read_data(1)[1]["p"], a["p"])
    np.testing.assert_array_equal(_xdmf_geometry(xdmf, 1), _pad(a["x"]))
    assert [e[0] for e in _pvd(xdmf.with_suffix(".pvd"))] == [0.0, 0.125]
