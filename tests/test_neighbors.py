"""Cell list equals brute force; overflow is detected and reported, never silent."""

import numpy as np
import pytest

from taichi_sph2.particles.domain import Domain
from taichi_sph2.particles.lattice import perturbed_lattice
from taichi_sph2.particles.neighbors import (
    CellList,
    NeighborOverflowError,
    brute_force_neighbors,
)

LAYOUTS = [
    (2, None), (2, [1.0, 1.0]), (2, [1.0, None]), (3, None), (3, [1.0, 1.0, 1.0]),
    (3, [None, 1.0, 1.0]),
]


def _same(nl, ref):
    return all(
        np.array_equal(np.sort(nl.nbr[i, : nl.count[i]]), ref[i]) for i in range(len(ref))
    )


@pytest.mark.parametrize("dim,box", LAYOUTS)
def test_cell_list_equals_brute_force(dim, box, rng):
    n = 12 if dim == 2 else 7
    dx = 1.0 / n
    dom = Domain.from_box(dim, box)
    x = dom.wrap(perturbed_lattice([n] * dim, dx, 0.5, seed=int(rng.integers(1 << 30))))
    rc = 2.4 * dx
    nl = CellList(dim).build(x, rc, dom, capacity=8 if dim == 2 else 16)
    ref = brute_force_neighbors(x, rc, dom)
    assert _same(nl, ref)
    assert np.array_equal(nl.count, [len(r) for r in ref])


@pytest.mark.parametrize("dim", [2, 3])
def test_uniform_random_cloud_and_small_periodic_box(dim, rng):
    """Uniform random points (clusters and voids); a box of only 2 cells per axis."""
    x = rng.uniform(0, 1, size=(300, dim))
    dom = Domain.from_box(dim, [1.0] * dim)
    rc = 0.45  # 2 cells per axis: offsets -1 and +1 alias and must be visited once
    nl = CellList(dim).build(x, rc, dom, capacity=400)
    assert _same(nl, brute_force_neighbors(x, rc, dom))


def test_clustered_overflow_is_grown_and_reported():
    rng = np.random.default_rng(7)
    cluster = 0.5 + 0.01 * rng.normal(size=(40, 2))
    background = rng.uniform(0, 1, size=(60, 2))
    x = np.vstack([cluster, background])
    dom = Domain.from_box(2, [1.0, 1.0])
    nl = CellList(2).build(x, 0.1, dom, capacity=8, on_overflow="grow")
    assert nl.grown_from == 8 and nl.capacity >= nl.max_count > 8
    assert _same(nl, brute_force_neighbors(x, 0.1, dom))
    with pytest.raises(NeighborOverflowError, match="capacity is 8"):
        CellList(2).build(x, 0.1, dom, capacity=8, on_overflow="error")


def test_coincident_particles_are_excluded_and_counted():
    x = np.array([[0.1, 0.1], [0.1, 0.1], [0.15, 0.1]])
    nl = CellList(2).build(x, 0.2, Domain.from_box(2, None), capacity=4)
    assert nl.n_coincident == 2  # the pair (0, 1) seen from both sides
    assert list(nl.count) == [1, 1, 2]


def test_box_smaller_than_two_support_radii_is_rejected():
    with pytest.raises(ValueError, match="twice the support radius"):
        CellList(2).build(np.zeros((2, 2)) + 0.1, 0.3, Domain.from_box(2, [0.5, 0.5]), 8)
