"""``python -m taichi_sph2 --help``, generated from conf/ and the code (issue #29).

Every group under conf/ (the scheme's sub-groups too) with its default, its options and, for
the groups a run is mostly about (scene, scheme), each option's one-line summary: the first
phrase of the option file's first comment. A group whose options are classes is described
by its package's docstring (``taichi_sph2.regularizers``, ``...kernels``, ...); the others by
:data:`GROUP_PURPOSE`. The examples are those of ``taichi_sph2/__main__.py``'s docstring. A new
option file, scene or scheme is therefore in the help without an edit here. Stored as Hydra's
``hydra/help/taichi_sph2`` (conf/config.yaml selects it) by
:func:`taichi_sph2.config.schema.register`.
"""

import importlib
import re
import textwrap
from pathlib import Path

import yaml

#: what a group without a package of classes is for (the others: their package's docstring)
GROUP_PURPOSE = {
    "scene": "what is simulated: the particles, the initial state, the exact solution and "
             "the physical coefficients; a scene names its default scheme",
    "scheme": "the numerics of a step: the support, the projection, the dissipation, the "
              "shifting (its sub-groups below)",
    "scheme/support": "each particle's kernel support",
    "scheme/projection": "the pressure solve",
    "scheme/hyperviscosity": "numerical dissipation after the viscous predictor",
    "scheme/shifting": "particle shifting",
    "scheme/reorder": "particle reordering by cell (memory locality)",
    "scheme/collision": "particle collisions (impacts on walls and between particles)",
    "scheme/integrator": "the positions' time integration (first order, or predictor-corrector)",
    "time": "the time step",
    "output": "metrics cadence, output times, snapshot formats and cadence, checkpoints",
    "objective": "what a run returns to a sweeper (hydra/sweeper=optuna)",
    "runtime": "the Taichi backend and precision",
    "neighbors": "the neighbour search",
    "experiment": "named studies (sweeps and their settings)",
    "sweep": "ready-made sweeps",
    "debug": "small fast runs",
    "debug_scene": "each scene's debug=tiny sizes (chosen with debug=tiny)",
    "launcher": "where sweeps run",
}
#: groups whose options are classes of a package: its docstring's first sentence describes it
GROUP_PACKAGE = {"regularizer": "taichi_sph2.regularizers", "kernel": "taichi_sph2.kernels"}
#: groups listed with a summary per option
SUMMARISED = ("scene", "scheme")
#: the order of the groups in the help (the rest after, alphabetically)
ORDER = ("scene", "scheme", "scheme/support", "scheme/projection", "scheme/hyperviscosity",
         "scheme/shifting", "scheme/reorder", "scheme/collision", "scheme/integrator", "regularizer", "kernel", "time", "output",
         "objective", "runtime", "neighbors", "experiment", "sweep", "debug", "debug_scene",
         "launcher")
WIDTH = 92


def conf_dir() -> Path:
    here = Path(__file__).resolve().parents[1]
    for cand in (here / "conf", here.parent / "conf"):  # installed package / source checkout
        if (cand / "config.yaml").exists():
            return cand
    raise FileNotFoundError("taichi_sph2 configuration directory (conf/) not found")


def summary(path: Path) -> str:
    """The first phrase of an option file's first comment block ('' if it has none)."""
    block: list[str] = []
    for line in path.read_text().splitlines():
        s = line.strip()
        if s.startswith("#") and not s.startswith("# @package"):
            block.append(s.lstrip("#").strip())
        elif block:
            break
    text = " ".join(block)
    return re.split(r" \(|: |\. |; ", text, maxsplit=1)[0].rstrip(".") if text else ""


def groups(conf: Path) -> dict[str, list[Path]]:
    """``group -> option files`` for every folder of conf/ holding yaml files (hydra/ not)."""
    out = {}
    for d in sorted(p for p in conf.rglob("*") if p.is_dir()):
        rel = d.relative_to(conf).as_posix()
        if rel.split("/")[0] == "hydra":
            continue
        files = sorted(d.glob("*.yaml"))
        if files:
            out[rel] = files
    return out


def defaults(conf: Path) -> dict[str, str]:
    """The default option of each group (conf/config.yaml; a scheme's sub-groups: those of
    the default scheme)."""
    out = {}
    root = yaml.safe_load((conf / "config.yaml").read_text())
    for item in root.get("defaults", []):
        if isinstance(item, dict):
            for k, v in item.items():
                if isinstance(v, str) and not k.startswith(("override", "optional")):
                    out[k] = v
    scene = out.get("scene")
    if scene and (conf / "scene" / f"{scene}.yaml").exists():
        for item in yaml.safe_load((conf / "scene" / f"{scene}.yaml").read_text()).get(
                "defaults", []):
            if isinstance(item, dict):
                for k, v in item.items():
                    if "scheme" in k:
                        out["scheme"] = v
    scheme = out.get("scheme")
    if scheme and (conf / "scheme" / f"{scheme}.yaml").exists():
        for item in yaml.safe_load((conf / "scheme" / f"{scheme}.yaml").read_text()).get(
                "defaults", []):
            if isinstance(item, dict):
                out.update({f"scheme/{k}": v for k, v in item.items()})
    return out


def purpose(group: str) -> str:
    if group in GROUP_PACKAGE:
        doc = importlib.import_module(GROUP_PACKAGE[group]).__doc__ or ""
        first = re.split(r"\. |, one |\n\n", " ".join(doc.split()), maxsplit=1)[0].rstrip(".")
        return first[0].lower() + first[1:] if first[:2] != first[:2].upper() else first
    return GROUP_PURPOSE.get(group, "")


def _wrap(words: list[str], indent: int) -> list[str]:
    lines, cur = [], ""
    for w in words:
        if cur and len(cur) + len(w) + 2 + indent > WIDTH:
            lines.append(cur + ",")
            cur = w
        else:
            cur = f"{cur}, {w}" if cur else w
    return lines + ([cur] if cur else [])


def groups_text(conf: Path | None = None) -> str:
    conf = conf or conf_dir()
    found = groups(conf)
    chosen = defaults(conf)
    order = [g for g in ORDER if g in found] + sorted(g for g in found if g not in ORDER)
    out = []
    for g in order:
        names = [p.stem for p in found[g]]
        head = f"{g}  {purpose(g)}"
        if g in chosen:
            head += f" (default: {chosen[g]})"
        out += textwrap.wrap(head, WIDTH, initial_indent="  ", subsequent_indent=" " * 6)
        pad = " " * 6
        if g in SUMMARISED:
            width = max(len(n) for n in names)
            for p in found[g]:
                out += textwrap.wrap(f"{p.stem:<{width}}  {summary(p)}", WIDTH,
                                     initial_indent=pad, subsequent_indent=pad + " " * (width + 2))
        else:
            out += [pad + line for line in _wrap(names, len(pad))]
    return "\n".join(out)


def examples() -> str:
    """The ``Examples::`` block of ``taichi_sph2/__main__.py``'s docstring."""
    src = (Path(__file__).resolve().parents[1] / "__main__.py").read_text()
    doc = src.split('"""', 2)[1]
    block = doc.split("Examples::", 1)[1].split("\n\n", 2)[1]
    return "\n".join("  " + line.strip() for line in block.splitlines() if line.strip())


HEADER = """taichi_sph2: higher-order SPH (SPH(2)) with regularized moment-matrix inverses.

Runs one scene with one scheme and writes runs/<scene>/<time>_<id>/ with metrics.csv,
snapshots/, pipeline.json and result.json. Default: the paper's dynamic Taylor-Green vortex
(periodic [-1,1]^2, U = 1 m/s, nu = 1e-3 m^2/s, dx = 0.05 m, no shifting, unregularized full
inverse, to t = 1 s) with the scheme that carries it past the layout's geometric limit;
scheme=paper is the paper's own, which breaks down at t = 0.26 s. Report on run directories:
taichi-sph2-report DIR.
Exit code: 0 ok, 1 failed, 2 invalid config or run directory, 3 diverged, 130 interrupted; a
sweep (-m): 0 if every run is ok, 130 if one was interrupted, else 1."""

SETTINGS = """  Any key of the composed config below can be overridden (scene.dx=0.025); a key that the
  chosen option does not have is refused, naming the options it has.
  output.format=[npz,vtu]       snapshots ParaView opens (snapshots/particles.pvd)
  output.checkpoint_every=0.1   checkpoints every 0.1 s of simulated time
  restart=RUN_DIR|auto          continue a run from its latest checkpoint, in its directory"""


def help_config() -> dict:
    """Hydra's help node (``app_name``, ``header``, ``footer``, ``template``)."""
    footer = ("Examples:\n" + examples()
              + "\n\nDocumentation: docs/ (docs/index.md). Hydra's own flags: --hydra-help.")
    template = ("${hydra.help.header}\n== Groups (group=option) ==\n" + groups_text()
                + "\n\n== Settings (key=value) ==\n" + SETTINGS
                + "\n\n== Config ==\n$CONFIG\n${hydra.help.footer}\n")
    def literal(text):  # nothing generated is an interpolation
        return text.replace("${", "\\${")

    template = template.replace(groups_text(), literal(groups_text()))
    return {"app_name": "taichi_sph2", "header": HEADER, "footer": literal(footer),
            "template": template}
