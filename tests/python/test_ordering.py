"""Bond order Q6 of a Lees–Edwards cell (pipeline/analysis/ordering.py) and its use:
ordered runs are left out of the critical fits."""
import itertools
import math

import numpy as np
import pytest

from pipeline.analysis import stage as analysis, ordering


def fcc(cells, spacing):
    """fcc positions in a cubic box of `cells` unit cells (nearest neighbours
    at spacing / sqrt(2))."""
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    points = [(np.array(c) + b) * spacing
              for c in itertools.product(range(cells), repeat=3) for b in basis]
    return np.array(points)


def cell(lx, ly, lz, offset=0.0):
    return np.array([[lx, 0, 0], [offset, ly, 0], [0, 0, lz]], float)


def test_fcc_gives_the_textbook_value_with_twelve_neighbours():
    spacing = 2.0 * math.sqrt(2.0)           # touching spheres of radius 1
    x = fcc(4, spacing)
    box = 4 * spacing
    b = ordering.bonds(cell(box, box, box), x, np.ones(len(x)))
    assert len(b) == 12 * len(x)             # every bond seen from both ends
    assert ordering.q6(b) == pytest.approx(0.5745, abs=1e-3)


def test_a_random_gas_is_disordered():
    rng = np.random.default_rng(1)
    x = rng.uniform(0, 20, size=(600, 3))
    value = ordering.q6(ordering.bonds(cell(20, 20, 20), x, np.full(600, 1.0)))
    assert value < 0.1
    assert not ordering.is_ordered(value)


def test_lees_edwards_images_are_found_across_y():
    # Two grains facing each other across y = Ly, with the image shifted in x
    # by the offset: touching only through the sheared image.
    lat = cell(10, 10, 10, offset=3.0)
    x = np.array([[1.0, 0.5, 5.0], [4.0, 9.0, 5.0]])   # image of the 2nd: (7-10, -1)
    b = ordering.bonds(lat, x, np.array([1.0, 1.0]))
    assert len(b) == 2
    assert np.linalg.norm(b[0]) == pytest.approx(1.5)
    # Without the offset the same grains are 3 apart in x: no bond.
    assert len(ordering.bonds(cell(10, 10, 10), x, np.array([1.0, 1.0]))) == 0


def test_a_sheared_lattice_keeps_its_order():
    # The same fcc crystal, whatever the Lees–Edwards offset, as long as it is
    # a lattice translation in x (the crystal then fits the sheared cell).
    spacing = 2.0 * math.sqrt(2.0)
    x = fcc(4, spacing)
    box = 4 * spacing
    for shift in (0.0, spacing, 3 * spacing):
        value = ordering.q6(ordering.bonds(cell(box, box, box, shift), x, np.ones(len(x))))
        assert value == pytest.approx(0.5745, abs=1e-3)


def test_final_frame_is_read_from_extended_xyz(tmp_path):
    frames = []
    for offset in (0.0, 3.0):
        frames.append("2\nLattice=\"10 0 0 %g 10 0 0 0 10\" Properties=species:S:1:pos:R:3:"
                      "radius:R:1:velo:R:3 Time=0\n"
                      "G 1.0 0.5 5.0 1.0 0 0 0\nG 4.0 9.0 5.0 1.0 0 0 0\n" % offset)
    path = tmp_path / "trajectory.xyz"
    path.write_text("".join(frames))
    lattice, positions, radii = ordering.read_final_frame(path)
    assert lattice[1, 0] == 3.0
    assert positions.shape == (2, 3) and list(radii) == [1.0, 1.0]
    path.write_text(frames[0] + "2\nLattice=\"10 0 0 0 10 0 0 0 10\"\n")
    with pytest.raises(ordering.OrderingError, match="cut short"):
        ordering.read_final_frame(path)


def _row(inertia, mu, q6, name):
    return {"inertia_target": inertia, "inertia": inertia, "run_dir": name, "q6": q6,
            "phi": 0.6 - inertia, "phi_err": 1e-3, "mu_eff": mu, "mu_eff_err": 1e-3,
            "sxx_syy": 1.0, "sxx_syy_err": 1e-2, "szz_syy": 0.9, "szz_syy_err": 1e-2}


def test_ordered_runs_are_left_out_of_the_critical_fit():
    rows = [_row(1e-3, 0.301, 0.05, "a"), _row(2e-3, 0.302, 0.40, "b"),
            _row(4e-3, 0.304, 0.06, "c"), _row(8e-3, 0.308, 0.05, "d")]
    rows[1]["mu_eff"] = 0.25          # what a crystallised cell does
    entry = analysis.critical_entry(rows, {"fit_points": 4})
    assert entry["excluded_ordered"] == ["b"]
    assert entry["n_fit_points"] == 3
    assert entry["mu_crit"]["mean"] == pytest.approx(0.3, abs=1e-3)


def test_too_few_disordered_runs_is_an_error():
    rows = [_row(1e-3, 0.30, 0.5, "a"), _row(2e-3, 0.30, 0.5, "b"), _row(4e-3, 0.30, 0.05, "c")]
    with pytest.raises(analysis.FitError, match="fewer than 2 disordered runs"):
        analysis.critical_entry(rows, {"fit_points": 4})


def test_the_measured_mu_of_i_left_to_the_fluidity_model_has_no_ordered_run():
    from pipeline.analysis import records as values
    from pipeline.analysis.tables import Table
    table = Table({"friction": np.array([0.1, 0.1, 0.1]), "inertia": np.array([1e-3, 2e-3, 4e-3]),
                   "mu_eff": np.array([0.26, 0.21, 0.27]), "mu_eff_err": np.full(3, 1e-3),
                   "q6": np.array([0.05, 0.41, np.nan])})
    rows = values.critical_series(table)
    assert [r.inertia for r in rows] == [1e-3, 4e-3]   # no q6 (nan): kept


# ---------------------------------------------------------------------------
# The decision on the Q6 history over the averaging window (issue 30)
# ---------------------------------------------------------------------------
def _xyz_frame(lattice, positions, radius, strain):
    flat = " ".join(f"{v:g}" for v in np.asarray(lattice).ravel())
    lines = [str(len(positions)),
             f'Lattice="{flat}" Properties=species:S:1:pos:R:3:radius:R:1:velo:R:3 '
             f"Time=0 Strain={strain:g}"]
    lines += [f"X {x:.6f} {y:.6f} {z:.6f} {radius:g} 0 0 0" for x, y, z in positions]
    return "\n".join(lines) + "\n"


def _trajectory(tmp_path, ordered_at):
    """A run's frames from strain 2 to 8 in steps of 0.5: a random packing in
    every frame except those listed in ``ordered_at`` (an fcc crystal)."""
    spacing = 2.0 * math.sqrt(2.0)
    crystal = fcc(4, spacing)
    box = 4 * spacing
    rng = np.random.default_rng(7)
    text = ""
    for k, strain in enumerate(np.arange(2.0, 8.01, 0.5)):
        x = crystal if k in ordered_at else rng.uniform(0, box, size=crystal.shape)
        text += _xyz_frame(cell(box, box, box), x, 1.0, strain)
    (tmp_path / "trajectory.xyz").write_text(text)
    return tmp_path


def test_a_history_crossing_the_cut_late_is_ordered(tmp_path):
    # the last two frames of thirteen are crystalline: ordered, as the final
    # frame also says
    columns = analysis.order_columns(_trajectory(tmp_path, ordered_at={11, 12}))
    assert columns["q6_frames"] == 13
    assert columns["q6_max"] == pytest.approx(0.5745, abs=1e-3)
    assert columns["order_state"] == ordering.ORDERED


def test_a_run_ordered_inside_its_window_is_ordered_even_if_its_final_frame_is_not(tmp_path):
    columns = analysis.order_columns(_trajectory(tmp_path, ordered_at={5, 6, 7}))
    assert columns["q6"] < ordering.NEAR_CUT_Q6          # the final frame alone: disordered
    assert columns["order_state"] == ordering.ORDERED


def test_the_state_of_a_history_uses_its_peak_and_the_margin_below_the_cut():
    calm = [0.05, 0.07, 0.06, 0.08]
    assert ordering.state_of_history(calm) == ordering.DISORDERED
    # rises late to just under the cut, within the margin: near the cut
    assert ordering.state_of_history(calm + [0.12, 0.19]) == ordering.NEAR_CUT
    assert ordering.state_of_history(calm + [0.12, 0.21]) == ordering.ORDERED
    assert ordering.state_of_history([0.05, 0.25, 0.06]) == ordering.ORDERED
    assert ordering.state_of_history([None, float("nan")]) is None
    assert ordering.NEAR_CUT_Q6 == pytest.approx(ordering.ORDERED_Q6 - ordering.ORDER_MARGIN)


def test_runs_near_the_cut_are_left_out_of_the_critical_fit_and_listed():
    rows = [_row(1e-3, 0.301, 0.05, "a"), _row(2e-3, 0.302, 0.05, "b"),
            _row(4e-3, 0.304, 0.06, "c"), _row(8e-3, 0.308, 0.05, "d")]
    rows[2].update(q6_max=0.19, order_state=ordering.NEAR_CUT)   # final frame 0.06
    rows[2]["mu_eff"] = 0.28
    entry = analysis.critical_entry(rows, {"fit_points": 4})
    assert entry["excluded_near_cut"] == ["c"]
    assert entry["excluded_ordered"] == []
    assert entry["n_fit_points"] == 3
    assert entry["mu_crit"]["mean"] == pytest.approx(0.3, abs=1e-3)


def test_a_final_frame_just_under_the_cut_counts_as_near_it_without_a_history():
    rows = [_row(1e-3, 0.301, 0.05, "a"), _row(2e-3, 0.302, 0.19, "b"),
            _row(4e-3, 0.304, 0.06, "c")]
    entry = analysis.critical_entry(rows, {"fit_points": 4})
    assert entry["excluded_near_cut"] == ["b"]


def test_a_critical_series_with_a_slope_of_the_wrong_sign_is_flagged():
    # Φ rising with I (2.5 errors of the slope) and μ_eff falling by less than
    # one: both flagged, with their significance; the right signs are not.
    rows = [_row(i, 0.30, 0.05, f"r{i}") for i in (1e-3, 2e-3, 4e-3, 8e-3)]
    for row in rows:
        row["phi"] = 0.60 + 0.5 * row["inertia"]
        row["phi_err"] = 1e-3
        row["mu_eff"] = 0.30 - 0.05 * row["inertia"]
    entry = analysis.critical_entry(rows, {"fit_points": 4})
    signs = entry["slope_signs"]
    assert entry["wrong_sign_slopes"] == ["slope_mu", "slope_phi"]
    z_phi = entry["slope_phi"]["mean"] / entry["slope_phi"]["err"]
    assert signs["slope_phi"]["z"] == pytest.approx(-z_phi)
    assert signs["slope_phi"]["verdict"].startswith("wrong sign (")
    assert signs["slope_mu"]["verdict"].startswith("not resolved (")
    good = [_row(i, 0.30 + 0.5 * i, 0.05, f"g{i}") for i in (1e-3, 2e-3, 4e-3, 8e-3)]
    assert analysis.critical_entry(good, {"fit_points": 4})["wrong_sign_slopes"] == []


def test_the_values_stage_leaves_near_cut_runs_out_of_mu_of_i_and_reports_them():
    from pipeline.analysis import records as values
    from pipeline.analysis.tables import Table
    table = Table({"friction": np.array([0.2, 0.2, 0.2]), "inertia": np.array([1e-3, 2e-3, 4e-3]),
                   "mu_eff": np.array([0.30, 0.31, 0.29]), "mu_eff_err": np.full(3, 1e-3),
                   "q6": np.array([0.05, 0.06, 0.07]), "q6_max": np.array([0.08, 0.09, 0.19]),
                   "order_state": np.array(["disordered", "disordered", "near_cut"]),
                   "run_dir": np.array(["critical/a", "critical/b", "critical/c"])})
    rows = values.critical_series(table)
    assert [r.inertia for r in rows] == [1e-3, 2e-3]
    assert values.order_states(table) == ["disordered", "disordered", "near_cut"]
