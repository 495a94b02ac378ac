"""The fluidity model of the two-material cell (pipeline/models/fluidity_model.py) against
known answers: the linear model as its I -> 0 limit, a manufactured solution of
the full equation, a local limit, the integral (lever-rule) identity, recovery of
a known A from synthetic data, notes for data the model cannot reach and
errors for malformed inputs."""
import dataclasses
import json
import math

import numpy as np
import pytest

import model_records as mr
from pipeline.analysis.measured import measured
from pipeline.analysis.records import SeriesRun
from pipeline.models import fluidity_model as fm
from pipeline.models import nonlocal_model

LY = 66.0                  # quick-profile box height (3 x 22 radii), any value works
MU = {0.1: 0.264, 0.2: 0.314, 0.5: 0.356}
SLOPE = 1.0                # dmu/dI of the synthetic rheologies
PAPER_INERTIA = 5e-4       # an I_glob below the synthetic systems' 2e-3


def line_rheology(mu_crit, slope=SLOPE):
    return fm.local_rheology(mu_crit, None, slope)[0]


# ---------------------------------------------------------------------------
# local rheology
# ---------------------------------------------------------------------------

def test_local_rheology_interpolates_the_points_and_inverts():
    pts = [(1e-3, 0.266, 0.001), (2e-3, 0.2675, 0.001), (4e-3, 0.271, 0.001)]
    r, notes = fm.local_rheology(0.264, pts, 2.0)
    assert notes == []
    assert r.value(0.0) == pytest.approx(0.264)
    assert r.value(2e-3) == pytest.approx(0.2675)
    assert r.value(3e-3) == pytest.approx(0.5 * (0.2675 + 0.271))
    assert r.value(8e-3) == pytest.approx(0.271 + 4e-3 * (0.271 - 0.2675) / 2e-3)   # last segment continued
    for I in (5e-4, 1.5e-3, 3e-3, 6e-3):
        assert r.inertia_at(r.value(I)) == pytest.approx(I)
    assert r.inertia_at(0.26) == 0.0            # below mu_crit: no local flow


def test_isotonic_fit_is_the_weighted_least_squares_non_decreasing_fit():
    # a violating pair pooled to its weighted mean; a run of violators pooled back
    assert fm.isotonic_fit(np.array([1.0, 3.0, 2.0, 4.0]), np.array([1.0, 1.0, 3.0, 1.0])) == \
        pytest.approx([1.0, 2.25, 2.25, 4.0])
    assert fm.isotonic_fit(np.array([1.0, 4.0, 3.0, 0.5]), np.ones(4)) == pytest.approx([1.0, 2.5, 2.5, 2.5])
    y = np.array([0.3, 0.1, 0.2, 0.5, 0.4])
    assert fm.isotonic_fit(y, np.ones(5)) == pytest.approx([0.2, 0.2, 0.2, 0.45, 0.45])


def test_local_rheology_merges_repeated_inertia_values():
    """Two runs at one I: one node at their weighted mean mu, every slope finite."""
    pts = [(1e-3, 0.266, 0.001), (2e-3, 0.268, 0.001), (2e-3, 0.270, 0.002), (4e-3, 0.272, 0.001)]
    r, notes = fm.local_rheology(0.264, pts)
    assert any("repeated" in n for n in notes)
    assert list(r.inertia) == pytest.approx([0.0, 1e-3, 2e-3, 4e-3])
    assert r.mu[2] == pytest.approx((0.268 * 4 + 0.270) / 5)    # weights 1/err^2
    assert np.all(np.isfinite(r.slope(np.array([5e-4, 1.5e-3, 3e-3, 8e-3]))))
    assert r.inertia_at(r.value(3e-3)) == pytest.approx(3e-3)


def test_local_rheology_refuses_nodes_that_do_not_increase():
    with pytest.raises(ValueError):
        fm.LocalRheology(np.array([0.0, 1e-3, 1e-3]), np.array([0.26, 0.27, 0.28]))
    with pytest.raises(ValueError):
        fm.LocalRheology(np.array([0.0, 1e-3, 2e-3]), np.array([0.26, 0.27, 0.27]))


def test_local_rheology_pools_a_decreasing_pair():
    r, notes = fm.local_rheology(0.264, [(1e-3, 0.268, 0.001), (2e-3, 0.266, 0.001), (4e-3, 0.27, 0.001)])
    assert "pooled" in notes[0]
    assert np.all(np.diff(r.mu) > 0)
    assert r.inertia[1] == pytest.approx(1.5e-3)         # the pooled pair: one node at the mean I
    assert r.value(1.5e-3) == pytest.approx(0.267)


# ---------------------------------------------------------------------------
# closed-form limit: the linear model
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("frac, f_up", [(0.5, 0.2), (0.7, 0.2), (0.5, 0.5)])
def test_vanishing_rate_gives_the_linear_model_with_ell_equal_A_d(frac, f_up):
    """As I_glob -> 0, (A d)^2 I'' = (mu(I) - tau) I becomes ell^2 g'' = (mu_crit - tau) g."""
    A = 0.6
    lo, up = line_rheology(MU[0.1]), line_rheology(MU[f_up])
    lin = nonlocal_model.solve_analytic(MU[0.1], MU[f_up], frac * LY, LY, A * fm.DIAMETER)
    sol = fm.solve_cell(lo, up, frac * LY, LY, A, 1e-9)
    assert sol["tau"] == pytest.approx(lin["tau"], abs=2e-6)
    exact = nonlocal_model.layer_average_profile(lin, sol["y"], sol["h"])
    assert np.max(np.abs(sol["shear_rate_ratio"] - exact)) < 1e-3 * np.max(exact)


def test_linear_limit_is_second_order_in_the_cell_size():
    A, lo, up = 0.6, line_rheology(MU[0.1]), line_rheology(MU[0.2])
    lin = nonlocal_model.solve_analytic(MU[0.1], MU[0.2], 0.5 * LY, LY, A * fm.DIAMETER)
    errors = [abs(fm.solve_cell(lo, up, 0.5 * LY, LY, A, 1e-10, n_cells=n)["tau"] - lin["tau"])
              for n in (120, 240, 480)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 1.8), (errors, orders)


def test_rate_dependence_is_linear_in_I_glob_near_zero():
    """tau(I_glob) = tau_lin + c I_glob + O(I_glob^2), c > 0 for a rate-strengthening mu(I)."""
    A, lo, up = 0.6, line_rheology(MU[0.1]), line_rheology(MU[0.2])
    tau0 = fm.solve_cell(lo, up, 0.5 * LY, LY, A, 1e-10)["tau"]
    d1 = fm.solve_cell(lo, up, 0.5 * LY, LY, A, 1e-5)["tau"] - tau0
    d2 = fm.solve_cell(lo, up, 0.5 * LY, LY, A, 2e-5)["tau"] - tau0
    assert d1 > 0
    assert d2 / d1 == pytest.approx(2.0, rel=1e-3)


# ---------------------------------------------------------------------------
# the full equation: manufactured solution
# ---------------------------------------------------------------------------

class ManufacturedRheology:
    """mu(I) = tau + ell^2 k^2 (b^2 - L^2 - L), L = ln(I/e): the local rheology for
    which I = e exp(b cos(k y)) solves (A d)^2 I'' = (mu(I) - tau) I.  It is
    nonlinear in I, so the solution is isolated (a profile linear in cos(k y)
    would be a resonant, non-unique one)."""

    def __init__(self, tau, ell2k2, e, b):
        self.tau, self.ell2k2, self.e, self.b = tau, ell2k2, e, b
        self.mu_crit = float("nan")          # not used when a guess is given

    def value(self, I):
        L = np.log(np.asarray(I, dtype=float) / self.e)
        return self.tau + self.ell2k2 * (self.b ** 2 - L ** 2 - L)

    def slope(self, I):
        I = np.asarray(I, dtype=float)
        return self.ell2k2 * (-2.0 * np.log(I / self.e) - 1.0) / I


def test_manufactured_solution_is_recovered_at_second_order():
    """I(y) = e_i exp(b_i cos(4 pi y / Ly)) with e_lo exp(b_lo) = e_up exp(b_up):
    I and I' are continuous at y = 0 and Ly/2, and each material's mu(I) is the
    one this profile implies.  tau and I must converge at second order."""
    Ly, A, tau = 40.0, 1.0, 0.3
    k = 4 * math.pi / Ly
    ell2k2 = (A * fm.DIAMETER * k) ** 2
    b_lo, b_up, e_lo = 0.5, 0.2, 1.0e-3
    e_up = e_lo * math.exp(b_lo - b_up)
    lo = ManufacturedRheology(tau, ell2k2, e_lo, b_lo)
    up = ManufacturedRheology(tau, ell2k2, e_up, b_up)
    errs_tau, errs_I = [], []
    for n in (60, 120, 240):
        h = Ly / n
        y = (np.arange(n) + 0.5) * h
        lower = y < Ly / 2
        exact = np.where(lower, e_lo * np.exp(b_lo * np.cos(k * y)), e_up * np.exp(b_up * np.cos(k * y)))
        # the mean of the exact profile, by fine quadrature (not the cell values)
        yf = (np.arange(200 * n) + 0.5) * Ly / (200 * n)
        I_glob = np.mean(np.where(yf < Ly / 2, e_lo * np.exp(b_lo * np.cos(k * yf)),
                                  e_up * np.exp(b_up * np.cos(k * yf))))
        start = (tau + 0.002, exact / I_glob * (1 + 0.05 * np.sin(2 * math.pi * y / Ly)))
        sol = fm.solve_cell(lo, up, Ly / 2, Ly, A, I_glob, n_cells=n, guess=start)
        errs_tau.append(abs(sol["tau"] - tau))
        errs_I.append(np.max(np.abs(sol["inertia"] - exact)) / I_glob)
    for errs in (errs_tau, errs_I):
        orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
        assert np.all(orders > 1.8), (errs, orders)
    assert errs_I[-1] < 1e-3 and errs_tau[-1] < 1e-4


def test_mean_rate_holds_to_its_own_tolerance_at_large_A():
    """The cell equations converge to a tolerance that grows with (A d/h)^2; the
    mean constraint has its own.  A start whose mean is 1e-6 off (within the cell
    tolerance at A = 30) must still end on mean(I) = I_glob."""
    lo, _ = fm.local_rheology(0.264, [(1.5e-3, 0.266, 1e-3), (6e-3, 0.272, 1e-3)])
    up = line_rheology(MU[0.2])
    sol = fm.solve_cell(lo, up, 0.7 * LY, LY, 30.0, 3e-3)
    again = fm.solve_cell(lo, up, 0.7 * LY, LY, 30.0, 3e-3,
                          guess=(sol["tau"], sol["shear_rate_ratio"] * (1 + 1e-6)))
    assert abs(np.mean(again["inertia"]) / 3e-3 - 1) < 10 * fm.MEAN_TOL
    assert again["tau"] == pytest.approx(sol["tau"], abs=1e-9)


# ---------------------------------------------------------------------------
# local limit, integral identity, Kamrin-Koval closure
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("closure", fm.CLOSURES)
def test_one_material_flows_at_its_local_rheology(closure):
    """Uniform material: I = I_glob everywhere and tau = mu(I_glob), whatever A."""
    r, _ = fm.local_rheology(0.3, [(1e-3, 0.302, 1e-3), (4e-3, 0.31, 1e-3)])
    for A in (0.1, 3.0):
        sol = fm.solve_cell(r, r, 0.5 * LY, LY, A, 2e-3, closure=closure)
        assert sol["tau"] == pytest.approx(float(r.value(2e-3)), abs=1e-12)
        assert np.allclose(sol["shear_rate_ratio"], 1.0, atol=1e-9)


def test_tau_is_the_rate_weighted_mean_of_the_local_friction():
    """Summing the discrete equation over the period: tau = sum mu_i(I) I / sum I (exact)."""
    lo, _ = fm.local_rheology(0.264, [(1.5e-3, 0.266, 1e-3), (6e-3, 0.272, 1e-3)])
    up = line_rheology(MU[0.2])
    sol = fm.solve_cell(lo, up, 0.7 * LY, LY, 0.8, 3e-3)
    lower = sol["y"] < 0.7 * LY
    I = sol["inertia"]
    mu = np.where(lower, lo.value(I), up.value(I))
    assert sol["tau"] == pytest.approx(np.sum(mu * I) / np.sum(I), abs=1e-12)


def test_kamrin_koval_closure_falls_to_the_soft_mu_crit_as_I_vanishes():
    """The K-K form has no linear-model limit: at small I_glob tau -> softer mu_crit."""
    lo, up = line_rheology(MU[0.1]), line_rheology(MU[0.2])
    lin = nonlocal_model.solve_analytic(MU[0.1], MU[0.2], 0.5 * LY, LY, 0.6 * fm.DIAMETER)["tau"]
    taus = [fm.solve_cell(lo, up, 0.5 * LY, LY, 0.6, I, closure="kamrin_koval")["tau"]
            for I in (1e-4, 1e-6, 1e-8)]
    assert taus[0] > taus[1] > taus[2] > MU[0.1]
    assert taus[2] - MU[0.1] < 1e-3 < lin - MU[0.1]


# ---------------------------------------------------------------------------
# calibration and predict()
# ---------------------------------------------------------------------------

SERIES_INERTIA = [1.5e-3, 3e-3, 6e-3, 1.2e-2]
GEOMETRY = {"A": (0.1, 0.2, 0.5), "B": (0.1, 0.2, 0.7), "C": (0.1, 0.5, 0.5)}   # f_lo, f_up, y_int/Ly


def synthetic_fluidity_inputs(A_true, I_glob=2e-3, n_layers=30, noise=0.02, mu_err=1e-3, seed=3):
    """Inputs of fm.predict generated by the model with A_true: System records
    and fits, their layer errors, the critical series' SeriesRun records, and
    the truth."""
    rng = np.random.default_rng(seed)
    mats = {f: mr.material(f, m, 5e-4, (SLOPE, 0.05), SERIES_INERTIA) for f, m in MU.items()}
    series = [SeriesRun(f, I, m + SLOPE * I, 5e-4) for f, m in MU.items() for I in SERIES_INERTIA]
    rheo = {f: fm.local_rheology(m, [(I, m + SLOPE * I, 5e-4) for I in SERIES_INERTIA])[0]
            for f, m in MU.items()}
    systems, fits, errors, truth = {}, {}, {}, {}
    for name, (f_lo, f_up, frac) in GEOMETRY.items():
        sol = fm.solve_cell(rheo[f_lo], rheo[f_up], frac * LY, LY, A_true, I_glob)
        y_frac = (np.arange(n_layers) + 0.5) / n_layers
        clean = fm.layer_average(sol, y_frac * LY)
        errors[name] = noise * np.ones(n_layers)
        noisy = clean + errors[name] * rng.standard_normal(n_layers)
        chi2 = float(np.sum(((noisy - clean) / errors[name]) ** 2)) if noise > 0 else 0.0
        truth[name] = {"tau": sol["tau"], "layers": clean, "chi2": chi2}
        mu_eff = (sol["tau"] + mu_err * rng.standard_normal(), mu_err)
        systems[name] = mr.system(name, mats[f_lo], mats[f_up], frac, LY, mu_eff, I_glob,
                                  mr.profile(y_frac * LY, noisy, y_frac))
        fits[name] = mr.fit(systems[name])
    return systems, fits, errors, series, truth


def predict(inputs, n_samples):
    systems, fits, errors, series = inputs[:4]
    return fm.predict(systems, fits, errors, series, n_samples=n_samples,
                      paper_inertia=PAPER_INERTIA)


@pytest.fixture(scope="module")
def synthetic_prediction():
    A_true = 0.7
    inputs = synthetic_fluidity_inputs(A_true, mu_err=5e-4)
    return A_true, inputs[-1], predict(inputs, n_samples=40)


def test_calibration_on_A_recovers_the_true_amplitude(synthetic_prediction):
    A_true, _, out = synthetic_prediction
    for cal in ("A", "all"):
        rec = out["calibrations"][cal]["A"]
        assert rec["err"] > 0
        assert abs(rec["mean"] - A_true) < 3 * rec["err"], (cal, rec)
    assert out["calibrations"]["all"]["chi2"] < 12          # 2 dof


def test_predictions_for_B_and_C_match_the_truth(synthetic_prediction):
    _, truth, out = synthetic_prediction
    for s in ("B", "C"):
        block = out["systems"][s]["prediction_calib_A"]
        assert abs(block["mu_eff"]["mean"] - truth[s]["tau"]) < 3 * block["mu_eff"]["err"]
        n = block["profile_layers_n"]
        assert n == 30
        # the profile at the calibrated A: chi2 above the noise-only value by
        # what the uncertainty of A explains
        chi2 = block["profile_chi2"]
        assert truth[s]["chi2"] < n + 4 * math.sqrt(2 * n)
        assert chi2["mean"] - truth[s]["chi2"] < 3 * chi2["err"], (chi2, truth[s]["chi2"])
        assert block["k_lo"]["mean"] > 0 and block["A_lo_over_A_up"]["mean"] > 1


def test_inertia_dependence_ends_on_the_linear_model(synthetic_prediction):
    _, _, out = synthetic_prediction
    dep = out["inertia_dependence"]
    assert dep["inertia"]["limit"] < dep["inertia"]["paper"] == PAPER_INERTIA < dep["inertia"]["profile"]
    for s, row in dep["mu_eff"].items():
        assert row["limit"] == pytest.approx(row["linear_model_ell_A_d"], abs=5e-6)
        assert row["limit"] < row["paper"] < row["profile"]         # rate strengthening


def test_output_is_plain_json(synthetic_prediction):
    json.dumps(synthetic_prediction[2], allow_nan=False)


def test_a_mu_eff_out_of_reach_is_a_note_not_an_error():
    inputs = synthetic_fluidity_inputs(0.7)
    systems = inputs[0]
    systems["A"] = dataclasses.replace(systems["A"], mu_eff=measured(0.9, 1e-3))  # out of any A's reach
    out = predict(inputs, n_samples=3)
    json.dumps(out, allow_nan=False)
    assert "calibration failed" in out["calibrations"]["A"]["A"]["absent"]
    assert "calibration failed" in out["calibrations"]["A"]["notes"]
    assert out["systems"]["B"]["prediction_calib_A"]["mu_eff"] == {"absent": "no calibrated A"}
    assert out["systems"]["B"]["prediction_calib_A"]["notes"] == "no calibrated A"
    assert out["inertia_dependence"]["mu_eff"]["B"] is None


@pytest.mark.parametrize("damage, message", [("no inertia", "system C: I_glob must be positive"),
                                             ("short error column", "29 layer errors for 30 layers"),
                                             ("no mu_eff error", "mu_eff of system B")])
def test_inputs_the_model_cannot_use_raise(damage, message):
    """Records the model cannot solve or draw from are a bug upstream, not data: they raise."""
    inputs = synthetic_fluidity_inputs(0.7)
    systems, _, errors = inputs[:3]
    if damage == "no inertia":
        systems["C"] = dataclasses.replace(systems["C"], inertia=math.nan)
    elif damage == "short error column":
        errors["A"] = errors["A"][:-1]
    else:
        systems["B"] = dataclasses.replace(systems["B"], mu_eff=measured(0.3, math.nan))
    with pytest.raises(ValueError, match=message):
        predict(inputs, n_samples=2)


def test_lever_rule_with_the_local_rheology_returns_tau_for_the_models_own_profile():
    """Parameter-free check: tau = sum r mu(I_glob r)/sum r on a noise-free model profile."""
    systems, fits, errors, series, truth = synthetic_fluidity_inputs(0.7, n_layers=240, noise=0.0)
    rheo = {f: fm.local_rheology(m, [(r.inertia, r.mu_eff, r.mu_eff_err) for r in series
                                     if r.friction == f])[0] for f, m in MU.items()}
    for name, system in systems.items():
        s = fm._system_inputs(system, fits[name], errors[name])
        assert fm.lever_rule(s, rheo) == pytest.approx(truth[name]["tau"], abs=2e-5)


def test_a_material_without_an_increasing_mu_of_I_is_a_note_not_an_error():
    """A data condition (the tiny smoke profile has one): the critical series of
    friction 0.5 falls with I.  C, which uses it, gets null predictions and a
    note; A and B are calibrated and predicted as before."""
    systems, fits, errors, series, _ = synthetic_fluidity_inputs(0.7)
    falling = mr.material(0.5, MU[0.5], 5e-4, (-1.0, 0.1), SERIES_INERTIA)
    systems["C"] = dataclasses.replace(systems["C"], upper=falling)
    series = [dataclasses.replace(r, mu_eff=MU[0.5] - 1e-3 * (k + 1)) if r.friction == 0.5 else r
              for k, r in enumerate(series)]
    out = predict((systems, fits, errors, series), n_samples=12)
    json.dumps(out, allow_nan=False)
    assert "friction 0.5" in out["notes"] and "0.5" not in out["local_rheology"]
    assert out["systems"]["C"]["notes"] == "no local rheology for friction 0.5"
    assert set(out["systems"]["C"]["prediction_calib_A"]["mu_eff"]) == {"absent"}
    assert out["systems"]["C"]["lever_rule_mu_eff"] == {"absent": "no local rheology for friction 0.5"}
    assert out["calibrations"]["all"]["systems_used"] == ["A", "B"]
    assert out["calibrations"]["A"]["A"]["mean"] > 0
    assert out["systems"]["B"]["prediction_calib_A"]["mu_eff"]["mean"] > MU[0.1]
    assert out["inertia_dependence"]["mu_eff"]["C"] is None
