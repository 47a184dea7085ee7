"""``ISPH``: the incompressible projection scheme (docs/isph.md §1-§8), one time step

    layout -> [wall_velocity] -> [free_surface] -> viscosity -> [hyperviscosity] -> [gravity]
           -> [deformation] -> projection [-> pressure_correction] -> [collision]
           -> position_update -> [shifting]

(``reorder``, if any, runs first). The components come from the scheme's sub-groups:
``support`` (the operators' support, docs/operators.md §9), ``projection`` (the pressure
solve: ``approximate``, the paper's PPE on the SPH(2) Laplacian, docs/isph.md §4.1-4.5;
``exact``, §4.6; ``orthogonal``, §4.7), ``hyperviscosity`` (none, order 4 or 8, §3.1-3.2),
``shifting`` (none or PS-A, §7), ``reorder`` (none or a cell order, §8), ``collision``
(none or the particle collisions of Kruisbrink et al. 2018, docs/free_surface.md §4.2) and
``integrator`` (``euler``: ``position_update``, first order; ``predictor_corrector``: the
operators on ``x* = x^n + dt u^n`` and the trapezoidal positions, §6.1). The physics
(viscosity, density, the velocity scale of the shifting, gravity) is the scene's
(``SceneSetup.physics``); wall particles (``kind``) bring the wall velocity, a free surface
(``SceneSetup.free_surface``) its detection and the pressure's Dirichlet rows
(docs/free_surface.md), gravity (``physics.g``) the body force; a scene without them has none
of these effects.

The presets (``conf/scheme``): ``paper`` (fixed support, approximate projection, nothing else:
the paper's scheme), ``accurate`` (the support that follows the deformation, the orthogonal
projection with the GMLS divergence, the order-8 hyperviscosity: the Taylor-Green scene's
default, docs/isph.md §1.4), ``shifted`` (the paper's with PS-A shifting) and ``walls``
(the lid-driven cavity's: the PPE by AMG-preconditioned GMRES and PS-A shifting of the fluid).
"""

from taichi_sph2.schemes.base import (RefusedPart, Scheme, deformation_first, located_part,
                                      no_keys_without_a_class)


def _keywords(part) -> set:
    """The keyword arguments a component (a class, a partial or an effect) accepts."""
    import inspect

    func = getattr(part, "func", part)
    cls = func if isinstance(func, type) else type(func)
    return set(inspect.signature(cls.__init__).parameters)


class ISPH(Scheme):
    name = "isph"

    def __init__(self, support=None, projection=None, hyperviscosity=None, shifting=None,
                 reorder=None, collision=None, integrator=None, label: str = "isph", layout_diagnostics: str = "sample_steps",
                 correction_gradient: str = "sph2", extra_effects: dict | None = None,
                 surface_isolated: float = 0.0, surface_interior: float = 0.75,
                 surface_sparse: float = 0.0):
        super().__init__(support, label, extra_effects, reorder)
        from taichi_sph2.effects.layout import Layout
        from taichi_sph2.effects.pressure_correction import PressureCorrection
        from taichi_sph2.effects.pressure_projection import PressureProjection

        parts = dict(projection=projection, hyperviscosity=hyperviscosity, shifting=shifting,
                     collision=collision, integrator=integrator)
        for key, part in parts.items():
            no_keys_without_a_class(key, part)
        if projection is None or (hasattr(projection, "keys") and not len(projection)):
            projection = PressureProjection
        self.projection = projection
        self.hyperviscosity = hyperviscosity or None
        self.shifting = shifting or None
        self.collision = collision or None
        self.integrator = integrator or None   # None: position_update (first order)
        self.layout_diagnostics = layout_diagnostics
        self.correction_gradient = correction_gradient
        # the options are the effects' own: build one of each now, so a bad value fails here
        located_part("scheme", lambda: Layout(diagnostics=layout_diagnostics),
               ("diagnostics", "layout_diagnostics"))
        located_part("scheme", lambda: PressureCorrection(gradient=correction_gradient),
               ("gradient", "correction_gradient"))
        probe = located_part("scheme.projection", lambda: self._make(self.projection, rho=1.0))
        if self.hyperviscosity is not None:
            located_part("scheme.hyperviscosity", lambda: self._make(self.hyperviscosity))
        if self.shifting is not None:
            located_part("scheme.shifting", lambda: self._make(self.shifting, U_max=1.0))
        if self.collision is not None:
            located_part("scheme.collision", lambda: self._make(self.collision))
        if self.integrator is not None:
            located_part("scheme.integrator", lambda: self._make(self.integrator))
        self._projection_class = type(probe)
        self._projection_probe = probe   # for messages: the option that built it (its values)
        self._clips_pressure = bool(getattr(probe, "clip_pressure", False))
        if not 0.0 <= surface_isolated < surface_interior <= 1.0:
            raise ValueError(f"scheme.surface_isolated={surface_isolated} and "
                             f"scheme.surface_interior={surface_interior}: need 0 <= isolated "
                             "< interior <= 1 (fractions of the lattice's lambda_min(A))")
        if not 0.0 <= surface_sparse < 1.0:
            raise ValueError(f"scheme.surface_sparse={surface_sparse}: need 0 <= sparse < 1 (a "
                             "fraction of the lattice's kernel sum)")
        self.surface = dict(isolated=float(surface_isolated), interior=float(surface_interior),
                            sparse=float(surface_sparse))

    @staticmethod
    def _make(part, **bound):
        """A component: a class or partial (called with ``bound``), or an effect already made
        (used as it is only once: every run needs its own)."""
        from taichi_sph2.effects.base import Effect

        if isinstance(part, Effect):
            return part
        return part(**bound)

    def check(self, scene) -> None:
        phys = scene.physics
        if phys is None or phys.nu is None or phys.rho is None:
            raise ValueError(f"scheme={self.label}: an incompressible flow scheme needs a scene "
                             "with a viscosity and a density (scene physics); this scene has "
                             "none (use scheme=kinematic or scheme=static)")
        if self._clips_pressure and not getattr(scene, "free_surface", False):
            raise ValueError(f"scheme={self.label}: scheme.projection.clip_pressure=true acts "
                             "only on a free surface (docs/free_surface.md §3), and this "
                             "scene has none (its pressure is defined up to a constant); use "
                             "scheme.projection.clip_pressure=false or a scheme without it "
                             "(scheme=free_surface, or the scene's default)")
        if getattr(scene, "free_surface", False):
            for part, key in ((self._projection_probe, "projection"),
                              (self._make(self.shifting, U_max=1.0)
                               if self.shifting is not None else None, "shifting")):
                if part is not None and not getattr(part, "supports_free_surface", True):
                    hint = (" (its surface-aware form: scheme/shifting=ps_a_ops)"
                            if key == "shifting" else "")
                    raise RefusedPart(f"scheme={self.label}: {{option}} is not available with "
                                      f"a free surface (docs/free_surface.md){hint}; use "
                                      "scheme=free_surface", "scheme/" + key, part)
        walls = bool((scene.kind != 0).any())
        if walls and not getattr(self._projection_class, "supports_walls", True):
            raise RefusedPart(f"scheme={self.label}: {{option}}: wall particles are not "
                              "supported yet (use scheme/projection=approximate, or "
                              "scheme=walls)", "scheme/projection", self._projection_probe)
        if getattr(self.support, "framed", False):
            from taichi_sph2.effects.shifting import Shifting

            if self.shifting is not None:
                raise ValueError(f"scheme/support={self.support.name}: scheme.shifting (its "
                                 "kernel-gradient force) assumes the isotropic kernel and is not "
                                 "available with a framed support; use scheme/support=fixed")
            lap = getattr(self._make(self.projection, rho=1.0), "laplacian", None)
            if lap == "classical":
                raise ValueError(f"scheme/support={self.support.name}: "
                                 "scheme.projection.laplacian=classical assumes the isotropic "
                                 "kernel and is not available with a framed support; use "
                                 "scheme/support=fixed")
            del Shifting

    def effects(self, scene) -> list:
        from taichi_sph2.effects.layout import Layout
        from taichi_sph2.effects.position_update import PositionUpdate
        from taichi_sph2.effects.pressure_correction import PressureCorrection
        from taichi_sph2.effects.viscosity import Viscosity
        from taichi_sph2.effects.wall_velocity import WallVelocity

        phys = scene.physics
        integrator = self._make(self.integrator) if self.integrator is not None else None
        out = integrator.head() if integrator is not None else []
        out.append(Layout(diagnostics=self.layout_diagnostics))
        if (scene.kind != 0).any():
            out.append(WallVelocity())
        if getattr(scene, "free_surface", False):
            from taichi_sph2.effects.free_surface import FreeSurface

            out.append(FreeSurface(**self.surface))
        out.append(Viscosity(nu=phys.nu))
        if self.hyperviscosity is not None:
            out.append(self._make(self.hyperviscosity))
        if phys.g is not None:
            from taichi_sph2.effects.gravity import Gravity

            out.append(Gravity(g=phys.g))
        out += deformation_first(self.support)
        projection = self._make(self.projection, rho=phys.rho, **(
            {"g": phys.g} if "g" in _keywords(self.projection) else {}))
        out.append(projection)
        if getattr(projection, "needs_correction", True):
            out.append(PressureCorrection(rho=phys.rho, gradient=self.correction_gradient))
        if self.collision is not None:
            out.append(self._make(self.collision))
        out += integrator.tail() if integrator is not None else [PositionUpdate()]
        if self.shifting is not None:
            out.append(self._make(self.shifting, U_max=phys.U))
        return out

    def describe(self) -> dict:
        out = super().describe()
        out.update(projection=self._projection_class.name,
                   hyperviscosity=None if self.hyperviscosity is None
                   else getattr(self._make(self.hyperviscosity), "order", None),
                   shifting=self.shifting is not None,
                   collision=self.collision is not None,
                   integrator=getattr(self._make(self.integrator), "name", "euler")
                   if self.integrator is not None else "euler")
        return out
