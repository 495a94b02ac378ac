"""The periodic finite-volume operator and its sparse solves (pipeline/models/finite_volume.py)."""
import numpy as np
import pytest

from pipeline.models import finite_volume as fv
from pipeline.models import nonlocal_model

N = 120


def test_the_matrix_is_the_operator_that_apply_laplacian_applies():
    rng = np.random.default_rng(4)
    faces, diag, u = rng.uniform(1, 5, N), rng.normal(size=N), rng.normal(size=N)
    expected = fv.apply_laplacian(faces, u) + diag * u
    assert fv.periodic_matrix(diag, faces) @ u == pytest.approx(expected, rel=1e-13, abs=1e-12)
    # the corners join the last cell to the first (periodic), the rows sum to diag
    dense = fv.periodic_matrix(np.zeros(N), faces).toarray()
    assert dense[0, -1] == faces[-1] and dense[-1, 0] == faces[-1]
    assert np.abs(dense.sum(axis=1)).max() < 1e-12


def test_periodic_solve_inverts_the_matrix():
    rng = np.random.default_rng(5)
    faces, diag, rhs = rng.uniform(1, 5, N), -rng.uniform(0.1, 1, N), rng.normal(size=N)
    x = fv.solve_periodic(diag, faces, rhs)
    assert fv.periodic_matrix(diag, faces) @ x == pytest.approx(rhs, abs=1e-12)


@pytest.mark.parametrize("shift", [0.0, 1e-12, 1e-6])
def test_bordered_solve_stays_accurate_when_the_leading_block_is_singular(shift):
    """The linearised steady state at I_glob -> 0: L + diag(tau - mu_crit) has the
    linear model's ground state g as null vector.  Bordered by the tau column (-g)
    and the mean row the system is regular, and one solve of it must hold to
    rounding (a block elimination through the leading block does not)."""
    h, ell2 = 66.0 / N, 1.44
    mu = np.where((np.arange(N) + 0.5) * h < 33.0, 0.264, 0.314)
    tau, g = nonlocal_model.discrete_ground_state(mu, np.full(N, ell2), h)
    faces, diag = ell2 / h ** 2, tau - mu + shift
    rhs = np.random.default_rng(6).normal(size=N + 1)
    x = fv.solve_bordered(diag, faces, -g, rhs)
    full = np.zeros((N + 1, N + 1))
    full[:N, :N] = fv.periodic_matrix(diag, np.full(N, faces)).toarray()
    full[:N, N], full[N, :N] = -g, 1.0 / N
    assert np.max(np.abs(full @ x - rhs)) < 1e-11
    assert np.all(np.isfinite(x)) and np.max(np.abs(x)) < 1e3
