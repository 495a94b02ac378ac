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
    from types import SimpleNamespace
    from pipeline.values import stage as values
    from pipeline.analysis.tables import Table
    table = Table({"friction": np.array([0.1, 0.1, 0.1]), "inertia": np.array([1e-3, 2e-3, 4e-3]),
                   "mu_eff": np.array([0.26, 0.21, 0.27]), "mu_eff_err": np.full(3, 1e-3),
                   "q6": np.array([0.05, 0.41, np.nan])})
    rows = values.critical_series(SimpleNamespace(critical_runs=table))
    assert [r["inertia"] for r in rows] == [1e-3, 4e-3]   # no q6 (nan): kept
