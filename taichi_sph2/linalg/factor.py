"""A sparse factorisation of an earlier step's matrix, kept as the preconditioner of later
steps' conjugate gradients (docs/isph.md §4.8).

The systems a run solves every step change slowly with the layout: the matrix of a few steps
ago is close to today's, and its exact inverse is a preconditioner under which CG needs a few
iterations where the Jacobi one needs hundreds (the orthogonal projection's ``S + eps I`` on a
stretched layout). :class:`ReusedFactor` keeps one factor and a rule for when to replace it:

* the first solve, a change of size, or an explicit :meth:`invalidate` (a reorder of the
  particles refactors the kept matrix in the new order instead, :meth:`permute`);
* the last solve needed more than ``refactor_iterations`` iterations and at least twice as many
  as the first solve with this factor (the layout has moved on; where a fresh factor needs as
  many, a new one would not help);
* the factor is ``max_age`` solves old;
* (with ``refactor_cost``) the iterations beyond those of the first solve with this factor,
  summed over the solves since it was made, reach ``refactor_cost``: the price of a new factor
  in iterations (the rent-or-buy rule: a new factor is bought once the extra iterations
  already paid for the aging one cost as much as it). Where the first solve needs many
  iterations anyway (the order-8 hyperviscosity's nested preconditioner: 7-10 with a fresh
  factor) the doubling rule above never fires and only this one bounds the drift.

Backends (``backend``): ``cholmod`` (a supernodal Cholesky, SuiteSparse's CHOLMOD through
scikit-sparse, optional: ``pip install 'taichi_sph2[cholmod]'``), ``superlu`` (SciPy's sparse
LU with a symmetric ordering, always available), ``auto`` (CHOLMOD where installed). The
factor is a preconditioner only: which backend made it changes the iterations, not the
solution beyond the solver's tolerance.

Precision (``precision``): ``f32`` (default) factors and solves in single precision, ``f64`` in
double. The preconditioner only chooses CG's search directions; the products, the residuals and
the iterates stay f64, so the solution meets the same f64 tolerance either way (mixed-precision
preconditioning; e.g. Carson & Higham 2018, SIAM J. Sci. Comput. 40:A817, for the iterative
refinement view). Measured on the default Taylor-Green scheme's projection matrix at N = 1600
(BENCHMARKS.md §25): SuperLU factors it 1.6x faster in f32 (155 against 250 ms) and solves 10 %
faster; the f32 solve differs from the exact inverse by 4e-5 (the matrix's condition number
times f32's rounding), far closer than the 6-13-step-old factor the run reuses. CHOLMOD
(scikit-sparse) factors in f64 whatever ``precision`` says.
"""

import time

import numpy as np

BACKENDS = ("auto", "cholmod", "superlu")
PRECISIONS = ("f32", "f64")


def check_options(backend=None, precision=None, refactor_cost=None, keys=None) -> None:
    """Refuse a factor option outside its values (``None``: not checked), naming the key:
    ``keys`` maps ``backend``/``precision``/``refactor_cost`` to the caller's config key (an
    effect's ``factor_backend``, ...)."""
    keys = {"backend": "factor backend", "precision": "factor precision",
            "refactor_cost": "refactor_cost", **(keys or {})}
    if backend is not None and backend not in BACKENDS:
        raise ValueError(f"{keys['backend']}={backend!r} is not one of {list(BACKENDS)}")
    if precision is not None and precision not in PRECISIONS:
        raise ValueError(f"{keys['precision']}={precision!r} is not one of {list(PRECISIONS)}")
    if refactor_cost is not None and not refactor_cost > 0:
        raise ValueError(f"{keys['refactor_cost']}={refactor_cost} must be > 0 (iterations) "
                         "or None")


def cholmod_available() -> bool:
    try:
        import sksparse.cholmod  # noqa: F401
    except ImportError:
        return False
    return True


def factorize(A, backend: str = "auto", precision: str = "f64"):
    """``(solve, name)``: ``solve(b)`` applies ``A^-1`` of the symmetric positive definite
    sparse ``A`` (f64 in and out; factored and solved in ``precision`` with SuperLU);
    ``name`` the backend that made it."""
    import scipy.sparse as sp

    check_options(backend, precision)
    A = sp.csc_matrix(A)
    if backend == "cholmod" or (backend == "auto" and cholmod_available()):
        from sksparse.cholmod import cholesky

        F = cholesky(A)
        return F.solve_A, "cholmod"
    import scipy.sparse.linalg as spla

    dtype = np.float32 if precision == "f32" else np.float64
    lu = spla.splu(A.astype(dtype), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                   options={"SymmetricMode": True})
    if dtype is np.float64:
        return lu.solve, "superlu"

    def solve(b):
        return lu.solve(np.asarray(b, dtype=np.float32, order="F")).astype(np.float64)

    return solve, "superlu"


class ReusedFactor:
    """One factor, reused across solves by the rule of the module docstring. Records of the
    last :meth:`preconditioner` call: ``refactored`` (bool), ``age`` (solves since the factor
    was made), ``factor_s`` (its cost), ``backend``."""

    def __init__(self, refactor_iterations: int = 12, max_age: int = 50, backend: str = "auto",
                 refactor_cost: float | None = None, precision: str = "f32"):
        if int(refactor_iterations) < 1 or int(max_age) < 1:
            raise ValueError(f"need refactor_iterations >= 1 (got {refactor_iterations}) and "
                             f"max_age >= 1 (got {max_age})")
        check_options(backend, precision, refactor_cost)
        self.refactor_iterations, self.max_age = int(refactor_iterations), int(max_age)
        self.refactor_cost = None if refactor_cost is None else float(refactor_cost)
        self.precision = precision
        self.backend = backend
        self.invalidate()

    def invalidate(self) -> None:
        self._solve, self._n, self.age, self._last_its = None, None, 0, 0
        self._fresh_its = None  # the iterations of the first solve with this factor
        self._excess = 0  # iterations beyond _fresh_its, summed over the solves since then
        self.refactored, self.factor_s, self.made_by = False, 0.0, None
        self._matrix = None  # what the factor was made from (a checkpoint keeps it)
        self._made_precision = self.precision  # ... and in which precision

    @property
    def matrix(self):
        """The matrix the kept factor was made from (SciPy CSR, read-only use), or None."""
        return self._matrix

    def due(self, n: int) -> bool:
        return (self._solve is None or n != self._n or self.age >= self.max_age
                or (self._last_its > self.refactor_iterations
                    and self._last_its >= 2 * max(self._fresh_its or 1, 1))
                or (self.refactor_cost is not None and self._excess >= self.refactor_cost))

    def preconditioner(self, n: int, matrix):
        """The solve to precondition this step's system of size ``n``; ``matrix()`` builds
        the system (assembled) when a new factor is due."""
        self.refactored = self.due(n)
        if self.refactored:
            self._make(matrix())
        self.age += 1
        return self._solve

    def refresh(self, matrix, precision: str = "f64"):
        """A new factor of this step's ``matrix()`` now, in ``precision`` (default f64), in
        place of the kept one: the retry of a solve that did not converge with a reused or
        single-precision factor. Counts as this step's factor (``refactored``); returns its
        solve."""
        check_options(precision=precision)
        self._make(matrix(), precision)
        self.refactored, self.age = True, 1
        return self._solve

    def _make(self, A, precision: str | None = None) -> None:
        import scipy.sparse as sp

        t0 = time.perf_counter()
        self._matrix = sp.csr_matrix(A)
        self._made_precision = precision or self.precision
        self._solve, self.made_by = factorize(self._matrix, self.backend,
                                                 self._made_precision)
        self.factor_s, self._n, self.age = time.perf_counter() - t0, A.shape[0], 0
        self._fresh_its, self._excess = None, 0

    def report(self, iterations: int) -> None:
        """The iterations the last solve took (the refactor rule's input)."""
        self._last_its = int(iterations)
        if self._fresh_its is None:
            self._fresh_its = int(iterations)
        else:
            self._excess += max(self._last_its - self._fresh_its, 0)

    def permute(self, perm) -> None:
        """The particles were reordered (``new[i] = old[perm[i]]``): the factor is made again
        from the kept matrix in the new order, so that the solves that follow are those of the
        same preconditioner (its age and history are kept)."""
        if self._matrix is None or len(perm) != self._matrix.shape[0]:
            self.invalidate()
            return
        age, last, fresh, excess = self.age, self._last_its, self._fresh_its, self._excess
        self._make(self._matrix[perm][:, perm], self._made_precision)
        self.age, self._last_its, self._fresh_its, self._excess = age, last, fresh, excess

    def checkpoint(self, prefix: str) -> dict:
        """What a restart needs to continue with the same factor (the matrix it was made from,
        its age, the last iteration count), as arrays keyed ``prefix + name``; empty without a
        factor."""
        if self._matrix is None:
            return {}
        A = self._matrix
        fresh = -1 if self._fresh_its is None else self._fresh_its
        return {prefix + "indptr": A.indptr, prefix + "indices": A.indices,
                prefix + "data": A.data,
                prefix + "meta": np.array([A.shape[0], self.age, self._last_its, fresh,
                                           self._excess,
                                           PRECISIONS.index(self._made_precision)])}

    def restore(self, saved: dict, prefix: str) -> None:
        """Continue from :meth:`checkpoint`'s arrays: the same factor, age and history."""
        import scipy.sparse as sp

        self.invalidate()
        if prefix + "meta" not in saved:
            return
        meta = [int(v) for v in saved[prefix + "meta"]]
        n, age, last, fresh = meta[:4]
        made = PRECISIONS[meta[5]] if len(meta) > 5 else "f64"  # before factor_precision: f64
        self._make(sp.csr_matrix((saved[prefix + "data"], saved[prefix + "indices"],
                                  saved[prefix + "indptr"]), shape=(n, n)), made)
        self.age, self._last_its = age, last
        self._fresh_its = None if fresh < 0 else fresh
        self._excess = meta[4] if len(meta) > 4 else 0   # checkpoints before refactor_cost: 0


def as_precond(solve):
    """A CG preconditioner from a factor's solve (contiguous f64 in and out)."""
    def apply(r):
        return np.asarray(solve(np.ascontiguousarray(r, dtype=np.float64)), dtype=np.float64)
    return apply
