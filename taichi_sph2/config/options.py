"""Config option names for messages: which option of a group (``scheme/projection``,
``scheme/shifting``, ...) builds a given part, read from the option files of conf/, so that a
refusal names what a user can type (``scheme/projection=orthogonal``), never an effect's
internal name (``orthogonal_projection``).

An option file names its class through its ``defaults`` chain (``ps_a_ops -> ps_a ->
base_shifting``, the schema of :mod:`taichi_sph2.config.schema`) and sets some keys; a part
matches an option when its class is the option's and, for every key the option's chain sets
that the part keeps as an attribute of the same name, the values agree (``ps_a`` and
``ps_a_ops`` differ in ``free_surface``, ``orthogonal`` and ``orthogonal_gmls`` in
``divergence``)."""

from functools import lru_cache
from pathlib import Path


def _conf() -> Path:
    from taichi_sph2.config.help import conf_dir

    return conf_dir()


@lru_cache(maxsize=None)
def _chain(group: str, option: str) -> tuple[str | None, dict]:
    """``(base schema name, the keys the option's chain sets)`` of ``conf/<group>/<option>``."""
    from omegaconf import OmegaConf

    node = OmegaConf.to_container(OmegaConf.load(_conf() / group / f"{option}.yaml"))
    base, keys = None, {}
    for d in node.pop("defaults", []) or []:
        if not isinstance(d, str) or d == "_self_":
            continue
        if d.startswith("base_"):
            base = d[len("base_"):]
        elif (_conf() / group / f"{d}.yaml").exists():
            b, k = _chain(group, d)
            base = base or b
            keys.update(k)
    keys.update(node)
    return base, keys


def options(group: str) -> list[str]:
    """Every option of ``conf/<group>/`` (file stems, sorted)."""
    d = _conf() / group
    return sorted(p.stem for p in d.glob("*.yaml")) if d.is_dir() else []


def options_for(group: str, part) -> list[str]:
    """The options of ``group`` whose files build ``part`` (a class, a partial of one, or an
    instance: its attributes then narrow the match); [] if none does."""
    from taichi_sph2.config.schema import group_classes

    func = getattr(part, "func", part)
    cls = func if isinstance(func, type) else type(func)
    names = {n for n, c, _, _ in group_classes().get(group, []) if c is cls}
    out = []
    for opt in options(group):
        base, keys = _chain(group, opt)
        if base not in names:
            continue
        if not isinstance(func, type):   # plain values only (an object attribute is no key)
            if any(hasattr(func, k) and isinstance(getattr(func, k), (bool, int, float, str))
                   and getattr(func, k) != v for k, v in keys.items()):
                continue
        out.append(opt)
    return out


def option_text(group: str, part) -> str:
    """``scheme/projection=orthogonal`` (or ``=orthogonal_gmls``) for a message: the options
    that build ``part``, or the group's list where none matches."""
    found = options_for(group, part)
    if len(found) == 1:
        return f"{group}={found[0]}"
    if found:
        return f"{group}={' or '.join(found)}"
    return f"{group} (one of {', '.join(options(group))})"


def config_keys(class_name: str) -> list[str] | None:
    """The keys of the structured config named ``class_name`` (``TaylorGreenConf``,
    ``OrthogonalProjectionConf``: a scene's config class or one that
    :func:`~taichi_sph2.config.structured.config_of` made), without ``_target_`` and
    ``_partial_``; None if no such config exists."""
    from dataclasses import fields

    from taichi_sph2.config.structured import _made
    from taichi_sph2.scenes.base import scene_classes

    candidates = [c.Config for c in scene_classes().values()] + list(_made.values())
    for c in candidates:
        if c.__name__ == class_name:
            return [f.name for f in fields(c) if f.name not in ("_target_", "_partial_")]
    return None


def unknown_key(path: str, class_name: str | None) -> str | None:
    """The message for ``path=...`` (``scene.dxx``) that the config does not have: the node's
    valid keys and the closest one, or, for a root name (``regulariser``), the closest group;
    None if nothing better than Hydra's own message can be said."""
    import difflib

    from taichi_sph2.config.schema import GROUPS

    parent, _, key = path.rpartition(".")
    if not parent:   # a group or root key that does not exist
        names = sorted({*GROUPS, "experiment", "sweep", "debug", "launcher", "study", "restart"})
        close = difflib.get_close_matches(key, names, n=1)
        hint = f"; did you mean {close[0]}?" if close else ""
        return (f"{path} is not a config group or key (the groups: {', '.join(names)}){hint}")
    keys = config_keys(class_name) if class_name else None
    if keys is None:
        return None
    close = difflib.get_close_matches(key, keys, n=1)
    hint = f"; did you mean {parent}.{close[0]}?" if close else ""
    return f"{path} is not an option of {parent} (its options: {', '.join(keys)}){hint}"
