"""Render a particle snapshot to a PNG, headless: the picture ParaView shows of a run.

    pip install pyvista   # optional tool for this script only (it pulls vtk), not a dependency
    python scripts/render_snapshot.py RUN/snapshots/particles.pvd \
        --out docs/figures/paraview_taylor_green.png --scalar lam --log

PATH is a ``.vtu`` or the ``.pvd`` collection written by ``taichi_sph2.io.snapshots``
(docs/metrics.md, "Snapshots"); from a ``.pvd`` the dataset nearest ``--time`` (default: the
last) is drawn, and its time goes into the title. ``--scalar`` names a point array; ``speed``
is |u|. Off-screen rendering (EGL/OSMesa of the vtk wheel); with neither, run under
``xvfb-run``."""

import argparse
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np


def pick(path: Path, time: float | None) -> tuple[Path, float | None]:
    """The .vtu to draw and its time (from the .pvd; a .vtu's time comes from the .pvd beside
    its folder when there is one)."""
    pvd = path if path.suffix == ".pvd" else path.parent.parent / "particles.pvd"
    if not pvd.exists():
        return path, time
    ds = [(float(d.get("timestep")), pvd.parent / d.get("file"))
          for d in ET.parse(pvd).getroot().iter("DataSet")]
    if path.suffix == ".vtu":
        return path, next((t for t, f in ds if f.resolve() == path.resolve()), time)
    if not ds:
        sys.exit(f"{pvd} lists no dataset")
    t, f = min(ds, key=lambda e: abs(e[0] - time)) if time is not None else ds[-1]
    return f, t


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("path", type=Path, help=".vtu or .pvd")
    ap.add_argument("--out", type=Path, default=Path("snapshot.png"))
    ap.add_argument("--scalar", default="lam", help="point array to colour by; speed = |u|")
    ap.add_argument("--log", action="store_true", help="log10 colour scale")
    ap.add_argument("--time", type=float, help="time to draw from a .pvd (default: last)")
    ap.add_argument("--title", default="", help="text before the time in the title")
    ap.add_argument("--size", type=int, nargs=2, default=(1000, 800))
    ap.add_argument("--point-size", type=float, default=9.0)
    a = ap.parse_args(argv)

    import pyvista as pv
    import vtk

    vtk.vtkLogger.SetStderrVerbosity(vtk.vtkLogger.VERBOSITY_OFF)  # "bad X server" noise
    vtu, t = pick(a.path, a.time)
    mesh = pv.read(vtu)
    if a.scalar == "speed":
        mesh.point_data["|u|"] = np.linalg.norm(mesh.point_data["u"], axis=1)
        name = "|u|"
    elif a.scalar in mesh.point_data:
        name = a.scalar
    else:
        sys.exit(f"{vtu} has no point array {a.scalar!r}; it has {list(mesh.point_data)}")
    label = {"lam": "lambda", "cond": "kappa(M)", "dH": "norm dH", "|u|": "speed"}.get(name, name)
    flat = np.ptp(mesh.points[:, 2]) == 0  # a 2D run: view the xy plane
    p = pv.Plotter(off_screen=True, window_size=tuple(a.size))
    p.set_background("white")
    p.add_mesh(mesh, scalars=name, log_scale=a.log, cmap="viridis", point_size=a.point_size,
               render_points_as_spheres=True,
               scalar_bar_args=dict(title=label + (" (log)" if a.log else ""), color="black",
                                    vertical=True, position_x=0.86, position_y=0.08,
                                    height=0.78, title_font_size=20, label_font_size=16))
    head = " ".join(s for s in (a.title, f"t = {t:.3g} s" if t is not None else "") if s)
    p.add_text(head or vtu.name, position="upper_edge", font_size=11, color="black")
    if flat:
        p.view_xy()
        p.enable_parallel_projection()
    p.reset_camera(bounds=mesh.bounds)
    if flat:
        p.camera.zoom(0.95)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = a.out.with_name(f".{a.out.name}.tmp.png")
    p.screenshot(tmp)
    tmp.replace(a.out)
    print(a.out)


if __name__ == "__main__":
    main()
