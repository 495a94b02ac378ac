"""The periodic finite-volume operator of the cell and its sparse solves.

On n equal cells of [0, Ly) (cell n-1 is the neighbour of cell 0) the flux
form of d/dy (ell^2 d/dy), with ``faces[i]`` = ell^2/h^2 on the face between
cells i and i+1, is the three-point operator

    (L u)_i = faces[i] (u[i+1] - u[i]) - faces[i-1] (u[i] - u[i-1]).

The linear model takes the ground state of mu_crit - L (``nonlocal_model``);
the fluidity model solves with L + diag(...) and, in its Newton steps, with
that matrix bordered by the mean-rate row and the tau column
(``fluidity_model``).
"""
from __future__ import annotations

import functools

import numpy as np
from scipy import sparse
from scipy.sparse import linalg as sparse_linalg


def apply_laplacian(faces, u):
    """L u of a periodic cell profile (faces: one coefficient per face, or one for all)."""
    flux = faces * (np.roll(u, -1) - u)       # through face i, from cell i+1 into cell i
    return flux - np.roll(flux, 1)


@functools.lru_cache(maxsize=8)
def _pattern(n, bordered):
    """(indptr, indices, order) of the CSC matrix whose entries ``_values``
    lists in the order diagonal, (i, i+1), (i+1, i)[, border column, border
    row]: built once per n, so that each solve only fills in numbers."""
    if n < 3:
        raise ValueError(f"need at least 3 cells, got {n}")
    i = np.arange(n)
    rows = [i, i, (i + 1) % n]
    cols = [i, (i + 1) % n, i]
    if bordered:
        rows += [i, np.full(n, n)]
        cols += [np.full(n, n), i]
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    size = n + int(bordered)
    # the entries' positions in the list, carried through the CSC conversion
    positions = sparse.csc_matrix((np.arange(1.0, rows.size + 1), (rows, cols)), shape=(size, size))
    positions.sort_indices()
    return positions.indptr, positions.indices, positions.data.astype(int) - 1


def _matrix(diag, faces, border_col=None):
    n = diag.size
    faces = np.broadcast_to(np.asarray(faces, dtype=float), (n,))
    values = [diag - faces - np.roll(faces, 1), faces, faces]
    if border_col is not None:
        values += [border_col, np.full(n, 1.0 / n)]
    indptr, indices, order = _pattern(n, border_col is not None)
    size = n + int(border_col is not None)
    return sparse.csc_matrix((np.concatenate(values)[order], indices, indptr), shape=(size, size))


def periodic_matrix(diag, faces):
    """L + diag(diag) as a sparse matrix."""
    return _matrix(np.asarray(diag, dtype=float), faces)


def _solve(matrix, rhs):
    # natural order: the only fill is in the last row and column (periodic
    # corners, border); partial pivoting keeps the solve accurate when the
    # leading block is (nearly) singular
    return sparse_linalg.splu(matrix, permc_spec="NATURAL").solve(np.asarray(rhs, dtype=float))


def solve_periodic(diag, faces, rhs):
    """x with (L + diag(diag)) x = rhs."""
    return _solve(periodic_matrix(diag, faces), rhs)


def solve_bordered(diag, faces, border_col, rhs):
    """x (n + 1 entries) with [[L + diag(diag), border_col], [1/n ... 1/n, 0]] x = rhs.

    One sparse LU of the whole bordered matrix: it stays regular when
    L + diag(diag) alone is singular, as the linearised steady state is at
    I_glob -> 0 (there its null vector is the linear model's ground state).
    """
    return _solve(_matrix(np.asarray(diag, dtype=float), faces, np.asarray(border_col, dtype=float)), rhs)
