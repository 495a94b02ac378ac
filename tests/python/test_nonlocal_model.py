"""Tests of pipeline/models/nonlocal_model.py (fig12 is drawn by test_figures.py)."""
import json
import math

import numpy as np
import pytest

from pipeline.models import nonlocal_model as nm

MU_LO, MU_UP, LY = 0.264, 0.314, 32.7


# --------------------------------------------------------------------------- analytic
def test_equal_materials_give_flat_profile():
    sol = nm.solve_analytic(0.3, 0.3, 0.4 * LY, LY, 3.0)
    assert sol["tau"] == pytest.approx(0.3, abs=1e-15)
    assert np.allclose(sol["shear_rate_ratio"], 1.0, atol=1e-12)
    assert sol["A_lo_over_A_up"] == pytest.approx(1.0)
    tau, _, g = nm.discrete_two_material(0.3, 0.3, 0.4 * LY, LY, 3.0, 64)
    assert tau == pytest.approx(0.3, abs=1e-12)
    assert np.allclose(g, 1.0, atol=1e-9)


@pytest.mark.parametrize("frac,ell", [(0.5, 0.8), (0.5, 5.0), (0.7, 2.0), (0.3, 12.0)])
def test_symmetric_cell_matches_closed_form(frac, ell):
    y_int = frac * LY
    sol = nm.solve_analytic(MU_LO, MU_UP, y_int, LY, ell)
    tau, k_lo, k_up = sol["tau"], sol["k_lo"], sol["k_up"]
    h_lo, h_up = y_int, LY - y_int
    assert MU_LO < tau < nm.volume_average_mu(MU_LO, MU_UP, y_int, LY) < MU_UP
    assert sol["shape_lo"] == "cos" and sol["shape_up"] == "cosh"
    assert k_lo == pytest.approx(math.sqrt(tau - MU_LO) / ell, rel=1e-13)
    assert k_up == pytest.approx(math.sqrt(MU_UP - tau) / ell, rel=1e-13)
    assert k_lo / k_up == pytest.approx(math.sqrt((tau - MU_LO) / (MU_UP - tau)), rel=1e-12)
    # matching condition and amplitude ratio, written out independently
    lhs, rhs = k_lo * math.tan(k_lo * h_lo / 2), k_up * math.tanh(k_up * h_up / 2)
    assert lhs == pytest.approx(rhs, rel=1e-10)
    assert k_lo * h_lo / 2 < math.pi / 2                      # cos stays positive
    assert sol["A_lo_over_A_up"] == pytest.approx(
        math.cosh(k_up * h_up / 2) / math.cos(k_lo * h_lo / 2), rel=1e-12)
    # vectorised bisection agrees with brentq
    assert nm.tau_of_ell(MU_LO, MU_UP, y_int, LY, ell) == pytest.approx(tau, abs=1e-15)
    # profile: positive, mean one, ODE satisfied, g and g' continuous at both interfaces
    y = np.linspace(0, LY, 20001)
    g = nm.analytic_profile(sol, y)
    assert g.min() > 0
    assert np.trapz(g, y) / LY == pytest.approx(1.0, rel=1e-8)
    eps = 1e-6 * LY
    for yi in (y_int, LY):
        # one-sided limits by linear extrapolation from each side
        l1, l2, r1, r2 = nm.analytic_profile(sol, [yi - eps, yi - 2 * eps, yi + eps, yi + 2 * eps])
        assert 2 * l1 - l2 == pytest.approx(2 * r1 - r2, rel=1e-8)
        dl = (nm.analytic_profile(sol, [yi - eps])[0] - nm.analytic_profile(sol, [yi - 2 * eps])[0]) / eps
        dr = (nm.analytic_profile(sol, [yi + 2 * eps])[0] - nm.analytic_profile(sol, [yi + eps])[0]) / eps
        assert dl == pytest.approx(dr, rel=1e-3, abs=1e-9 * max(abs(dl), 1.0) + 1e-7)
    h = 1e-3
    for yy, mu in ((0.25 * y_int, MU_LO), (y_int + 0.5 * h_up, MU_UP)):
        g3 = nm.analytic_profile(sol, [yy - h, yy, yy + h])
        d2 = (g3[0] - 2 * g3[1] + g3[2]) / h ** 2
        assert ell ** 2 * d2 == pytest.approx((mu - tau) * g3[1], rel=1e-4, abs=1e-10)
    assert nm.matching_residual(tau, MU_LO, MU_UP, y_int, LY, ell) == pytest.approx(0.0, abs=1e-12)


def test_tau_bounds_and_monotone_in_ell():
    ells = np.geomspace(0.05, 500, 60)
    taus = nm.tau_of_ell(MU_LO, MU_UP, 0.7 * LY, LY, ells)
    assert np.all(np.diff(taus) > 0)
    mean = nm.volume_average_mu(MU_LO, MU_UP, 0.7 * LY, LY)
    # ell -> 0 (local limit): flow confined to the soft layer, tau - mu_lo < (pi ell/h_lo)^2
    assert 0 < taus[0] - MU_LO < (math.pi * ells[0] / (0.7 * LY)) ** 2
    assert taus[-1] == pytest.approx(mean, abs=1e-5)           # ell -> oo: uniform flow
    assert np.all((taus > MU_LO) & (taus < mean))


@pytest.mark.parametrize("frac", [0.5, 0.7])
def test_tau_asymptotics(frac):
    """Both limits of tau(ell), derived by expanding the matching condition."""
    h_lo, h_up, delta = frac * LY, (1 - frac) * LY, MU_UP - MU_LO
    mean = nm.volume_average_mu(MU_LO, MU_UP, h_lo, LY)
    for ell in (3 * LY, 10 * LY):        # tau = mean - delta^2 h_lo^2 h_up^2 / (12 ell^2 Ly^2)
        shift = nm.tau_of_ell(MU_LO, MU_UP, h_lo, LY, ell) - mean
        assert shift / (-delta ** 2 * h_lo ** 2 * h_up ** 2 / (12 * ell ** 2 * LY ** 2)) == \
            pytest.approx(1, abs=1e-4)
    for ell in (0.02, 0.004):            # tau = mu_lo + (pi ell/h_lo)^2 (1 - 4 ell/(h_lo sqrt(delta)))
        shift = nm.tau_of_ell(MU_LO, MU_UP, h_lo, LY, ell) - MU_LO
        assert shift / ((math.pi * ell / h_lo) ** 2 * (1 - 4 * ell / (h_lo * math.sqrt(delta)))) == \
            pytest.approx(1, abs=5e-4)


def test_cumulative_integral_matches_quadrature():
    from scipy import integrate
    sol = nm.solve_analytic(MU_LO, MU_UP, 0.7 * LY, LY, 1.5)
    for b in (3.0, 0.7 * LY, 27.0, LY, 1.6 * LY):
        ref, _ = integrate.quad(lambda y: nm.analytic_profile(sol, y), 0.0, b, points=[0.7 * LY, LY],
                                limit=200, epsabs=1e-12)
        assert nm.analytic_cumulative(sol, b) == pytest.approx(ref, rel=1e-10)
    assert nm.analytic_cumulative(sol, LY) == pytest.approx(LY, rel=1e-13)


def test_swapped_materials_mirror_the_solution():
    a = nm.solve_analytic(MU_LO, MU_UP, 0.3 * LY, LY, 2.0)
    b = nm.solve_analytic(MU_UP, MU_LO, 0.7 * LY, LY, 2.0)     # same cell upside down
    assert b["tau"] == pytest.approx(a["tau"], abs=1e-14)
    assert b["shape_lo"] == "cosh" and b["shape_up"] == "cos"
    assert b["A_lo_over_A_up"] == pytest.approx(1 / a["A_lo_over_A_up"], rel=1e-12)


# --------------------------------------------------------------------------- discretised
def _orders(ns, errs):
    return [math.log(errs[i] / errs[i + 1]) / math.log(ns[i + 1] / ns[i]) for i in range(len(ns) - 1)]


@pytest.mark.parametrize("ell_up", [None, 4.0])
def test_discrete_eigenvalue_converges_second_order_aligned(ell_up):
    # interface on a cell face for every n: clean second order
    ell, y_int = 2.0, 0.5 * LY
    exact = nm.solve_analytic(MU_LO, MU_UP, y_int, LY, ell, ell_up=ell_up)
    ns = [40, 80, 160, 320, 640]
    errs, prof = [], []
    for n in ns:
        tau, y, g = nm.discrete_two_material(MU_LO, MU_UP, y_int, LY, ell, n, ell_up=ell_up)
        assert g.min() > 0
        errs.append(abs(tau - exact["tau"]))
        prof.append(np.max(np.abs(g - nm.analytic_profile(exact, y))))
    assert all(1.9 < p < 2.1 for p in _orders(ns, errs)), _orders(ns, errs)
    assert all(1.8 < p < 2.2 for p in _orders(ns, prof)), _orders(ns, prof)
    assert errs[-1] < 1e-7


def test_discrete_eigenvalue_converges_misaligned_interface():
    # interface inside a cell: the constant of the h^2 term depends on where the
    # interface cuts its cell, so the local order scatters; the trend is h^2
    ell, y_int = 5.0, (0.5 + 1 / (3 * math.pi)) * LY
    exact = nm.solve_analytic(MU_LO, MU_UP, y_int, LY, ell)["tau"]
    ns = np.array([37, 75, 151, 303, 607, 1215])
    errs = np.array([abs(nm.discrete_two_material(MU_LO, MU_UP, y_int, LY, ell, n)[0] - exact)
                     for n in ns])
    slope = -np.polyfit(np.log(ns), np.log(errs), 1)[0]
    assert 1.7 < slope < 2.5, slope
    scaled = errs * (ns / ns[0]) ** 2
    assert scaled.max() < 3 * errs[0]                          # e(h) <= C h^2 with one C


def test_sparse_and_dense_eigensolvers_agree():
    args = (MU_LO, MU_UP, 0.7 * LY, LY, 2.0)
    tau_d, _, g_d = nm.discrete_two_material(*args, 1400)
    mu = np.repeat([MU_LO, MU_UP], [980, 420])
    tau_s, g_s = nm.discrete_ground_state(mu, np.full(1400, 4.0), LY / 1400, dense_max=0)
    assert tau_s == pytest.approx(tau_d, abs=1e-10)   # both at ~eps*||M|| ~ 1e-12
    assert np.allclose(g_s, g_d, atol=1e-8)


# --------------------------------------------------------------------------- lever rule
@pytest.mark.parametrize("n_layers,frac", [(40, 0.5), (40, 0.7), (37, 0.7), (25, 0.5)])
def test_lever_rule_recovers_tau_from_layer_profile(n_layers, frac):
    sol = nm.solve_analytic(MU_LO, MU_UP, frac * LY, LY, 1.5)
    y = (np.arange(n_layers) + 0.5) * LY / n_layers
    r = nm.layer_average_profile(sol, y, LY / n_layers)
    W_lo, W_up = nm.strain_weights(y, r, frac * LY, LY)
    assert (W_lo + W_up) == pytest.approx(LY, rel=1e-6)       # profile averages to one
    tau = nm.lever_rule(MU_LO, MU_UP, W_lo, W_up)
    # exact when layers meet the interfaces on their faces; a layer cut by an
    # interface is split by length, which is off by O(dy^2 g')
    aligned = abs(frac * n_layers - round(frac * n_layers)) < 1e-9
    assert tau == pytest.approx(sol["tau"], abs=1e-13 if aligned else 2e-4)
    # the model's own weights satisfy it exactly
    assert nm.lever_rule(MU_LO, MU_UP, sol["W_lo"], sol["W_up"]) == pytest.approx(sol["tau"], abs=1e-14)


# --------------------------------------------------------------------------- calibration
@pytest.mark.parametrize("ell,frac,mus", [(0.8, 0.5, (0.264, 0.314)), (6.0, 0.7, (0.264, 0.314)),
                                          (2.5, 0.5, (0.264, 0.356)), (2.5, 0.4, (0.356, 0.264))])
def test_calibration_recovers_known_ell(ell, frac, mus):
    tau = nm.tau_of_ell(mus[0], mus[1], frac * LY, LY, ell)
    assert nm.calibrate_ell(tau, mus[0], mus[1], frac * LY, LY) == pytest.approx(ell, rel=1e-8)
    assert nm._calibrate_vec(np.array([tau]), mus[0], mus[1], frac * LY, LY)[0] == pytest.approx(ell, rel=1e-8)


@pytest.mark.parametrize("mu_eff", [0.25, 0.264, 0.289, 0.30, float("nan")])
def test_calibration_outside_window_raises(mu_eff):
    # window for A: (mu_lo, thickness-weighted mean) = (0.264, 0.289)
    with pytest.raises(nm.CalibrationError):
        nm.calibrate_ell(mu_eff, MU_LO, MU_UP, 0.5 * LY, LY)


def test_global_calibration_recovers_shared_ell():
    ell = 1.7
    geo = [(0.264, 0.314, 0.5), (0.264, 0.314, 0.7), (0.264, 0.356, 0.5)]
    mu_lo = np.array([g[0] for g in geo])
    mu_up = np.array([g[1] for g in geo])
    y_int = np.array([g[2] for g in geo]) * LY
    taus = nm.tau_of_ell(mu_lo, mu_up, y_int, LY, ell)
    best, chi2, at_bound = nm.calibrate_ell_global(taus, np.full(3, 0.003), mu_lo, mu_up, y_int,
                                                   np.full(3, LY))
    assert best[0] == pytest.approx(ell, rel=1e-6)
    assert chi2[0] < 1e-12 and not at_bound[0]


# --------------------------------------------------------------------------- predict()
REQUIRED_PREDICTION = ("mu_eff", "k_lo", "k_up", "A_lo_over_A_up", "profile")


def _assert_strict_json(obj):
    json.dumps(obj, allow_nan=False)


def test_predict_synthetic_returns_all_keys_and_recovers_ell():
    critical, systems = nm.synthetic_inputs(ell=1.5, noise=0.0)
    out = nm.predict(critical, systems, n_samples=120)
    _assert_strict_json(out)
    assert out["diameter"] == 2.0
    for cal in ("A", "all"):
        assert out["calibrations"][cal]["ell"]["mean"] == pytest.approx(1.5, rel=1e-6)
        assert out["calibrations"][cal]["ell_over_d"]["mean"] == pytest.approx(0.75, rel=1e-6)
        assert out["calibrations"][cal]["ell"]["err"] > 0
    for name in "ABC":
        s = out["systems"][name]
        for key in ("prediction_calib_A", "prediction_calib_all", "prediction"):
            for q in REQUIRED_PREDICTION:
                assert q in s[key]
        assert s["prediction"] == s["prediction_calib_all"]
        for q in ("mu_eff", "k_lo", "k_up", "A_lo_over_A_up"):
            assert s["prediction"][q]["mean"] == pytest.approx(s["measured"][q]["mean"], rel=1e-6)
            assert s["measured"][q]["err"] is not None
        assert s["prediction"]["profile_rms_deviation"] < 1e-6
        prof = s["prediction"]["profile"]
        assert len(prof["y"]) == len(prof["shear_rate_ratio"]) > 100
        # layers split at the interfaces: the lever rule matches mu_eff closely
        assert s["lever_rule_mu_eff"]["mean"] == pytest.approx(s["measured"]["mu_eff"]["mean"], abs=1e-6)
        assert s["lever_rule_mu_eff"]["err"] > 0
        pf = out["parameter_free"][name]
        assert pf["k_ratio_model"]["mean"] == pytest.approx(pf["k_ratio_measured"]["mean"], rel=1e-6)


def test_predict_is_reproducible():
    critical, systems = nm.synthetic_inputs(ell=1.5, noise=0.02)
    a = nm.predict(critical, systems, n_samples=50)
    b = nm.predict(critical, systems, n_samples=50)
    assert json.dumps(a) == json.dumps(b)


def test_predict_paper_numbers():
    critical, systems = nm.paper_inputs()
    out = nm.predict(critical, systems, n_samples=100)
    _assert_strict_json(out)
    pa = {k: out["systems"][k]["prediction_calib_A"]["mu_eff"]["mean"] for k in "ABC"}
    # the calibrated length, put into the independent finite-volume solver, gives
    # back A's measured mu_eff (not a copy of the input: another method)
    ell, Ly = out["calibrations"]["A"]["ell"]["mean"], systems["A"]["Ly"]
    tau, _, _ = nm.discrete_two_material(0.264, 0.314, 0.5 * Ly, Ly, ell, 1600)
    assert tau == pytest.approx(0.275, abs=1e-5)
    assert 0.264 < pa["B"] < pa["A"] < pa["C"] < 0.31          # B softer, C harder than A
    assert "no lever rule" in out["systems"]["A"]["notes"]      # no profiles given


def _bad_inputs():
    critical, systems = nm.synthetic_inputs(ell=1.5)
    systems["A"]["mu_eff"] = {"mean": 0.25, "err": float("nan")}    # below both mu_crit
    systems["B"]["mu_eff"] = {"mean": 0.30, "err": None}             # above the window
    systems["C"]["friction_upper"] = 0.9                             # material not in critical.json
    systems["D"] = "garbage"
    systems["E"] = {"friction_lower": 0.1, "friction_upper": 0.2, "interface": 1.5}
    systems["F"] = {"friction_lower": 0.1, "friction_upper": 0.2, "interface": 0.5, "Ly": 30.0,
                    "profile": {"y": [1, 2, 3], "shear_rate_ratio": [1, 2]}}
    return critical, systems


def test_predict_does_not_raise_on_degenerate_inputs():
    critical, systems = _bad_inputs()
    out = nm.predict(critical, systems, n_samples=60)
    _assert_strict_json(out)
    assert out["calibrations"]["A"]["ell"]["mean"] is None
    assert "outside" in out["calibrations"]["A"]["notes"]
    assert "outside" in out["systems"]["A"]["notes"]
    assert "no critical.json material" in out["systems"]["C"]["notes"]
    assert out["systems"]["C"]["prediction"]["mu_eff"]["mean"] is None
    for name in "DEF":
        assert out["systems"][name]["notes"]
    assert out["parameter_free"]["A"]["k_ratio_model"]["mean"] is None
    # global calibration still runs on what is usable (A, B) and says so
    assert out["calibrations"]["all"]["systems_used"] == ["A", "B"]


@pytest.mark.parametrize("critical,systems", [({}, {}), (None, None), ({"materials": {}}, {"A": {}}),
                                              ({"materials": {"0.1": {"friction": 0.1}}}, {"B": {}})])
def test_predict_handles_empty_inputs(critical, systems):
    out = nm.predict(critical, systems, n_samples=10)
    _assert_strict_json(out)
    assert out["calibrations"]["A"]["ell"]["mean"] is None
    assert out["calibrations"]["A"]["notes"]


def test_predict_nan_mu_crit_errors_are_treated_as_exact():
    critical, systems = nm.synthetic_inputs(ell=1.5)
    for m in critical["materials"].values():
        m["mu_crit"]["err"] = float("nan")
    out = nm.predict(critical, systems, n_samples=40)
    _assert_strict_json(out)
    assert "treated as exact" in out["systems"]["A"]["notes"]
    assert out["calibrations"]["A"]["ell"]["mean"] == pytest.approx(1.5, rel=1e-6)


def test_a_length_too_short_for_the_cell_gives_no_prediction_not_a_crash():
    # cosh(k h / 2) beyond the double range: the smoke profile's junk data
    # calibrated such an ell once (2026-12-18) and `pipeline values` crashed.
    import numpy as np
    s = {"mu_lo": (0.26, 0.001), "mu_up": (0.31, 0.001), "y_int": 20.0, "Ly": 40.0,
         "y": np.array([]), "r": np.array([])}
    samples = {"mu_lo": np.full(4, 0.26), "mu_up": np.full(4, 0.31)}
    entry = nm._prediction_entry(s, 1e-4, np.full(4, 1e-4), samples)
    assert entry["mu_eff"]["mean"] is None and entry["profile"] is None
