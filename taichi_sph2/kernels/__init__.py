"""SPH smoothing kernels. ``make_kernel(name, dim)`` is the registry used by the API and config."""


from taichi_sph2.kernels.base import SPHKernel
from taichi_sph2.kernels.spline import CubicSpline, QuinticSpline
from taichi_sph2.kernels.wendland import WendlandC2, WendlandC4

KERNELS: dict[str, type[SPHKernel]] = {
    k.name: k for k in (WendlandC2, WendlandC4, CubicSpline, QuinticSpline)
}


def make_kernel(name: str, dim: int) -> SPHKernel:
    if name not in KERNELS:
        raise ValueError(f"kernel={name!r} is not one of {sorted(KERNELS)}")
    return KERNELS[name](dim)


__all__ = ["KERNELS", "SPHKernel", "make_kernel"]
