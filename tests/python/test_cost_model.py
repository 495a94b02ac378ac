"""The seconds-per-grain-step model behind `pipeline status` and Slurm time requests."""
import json
import math
import types

import pytest

from pipeline.run import cost


# the table's own numerics at any I: a fixed tolerance and dt = 0.05 t0
FIXED = {"tolerance_strain_step": 0.0, "dt_scale": 0.05}


def fake_run(set_name, inertia, grains=500, strain=4.0, numerics=FIXED,
             contact={"friction": cost.TABLE_FRICTION}):
    """A run at the table's numerics and friction unless `numerics` or
    `contact` say otherwise ({}: the simulator's defaults)."""
    config = {"grains": {"count": grains, "radius_min": 1.0, "radius_max": 1.0},
              "drive": {"inertia": inertia, "strain": strain, "pressure": 1.0},
              "numerics": dict(numerics), "contact": dict(contact)}
    return types.SimpleNamespace(set_name=set_name, config=config)


def finished(tmp_path, run, wall_seconds):
    folder = tmp_path / f"{run.set_name}-{run.config['drive']['inertia']:g}"
    folder.mkdir()
    (folder / "summary.json").write_text(json.dumps({"wall_seconds": wall_seconds}))
    return run, types.SimpleNamespace(final=folder)


def test_default_rate_interpolates_the_table_and_is_constant_beyond_it():
    table = cost.DEFAULT_RATE_BY_INERTIA
    for inertia, rate in table:
        assert cost.default_rate(inertia) == pytest.approx(rate)
    (i0, r0), (i1, r1) = table[0], table[1]
    middle = math.sqrt(i0 * i1)
    assert cost.default_rate(middle) == pytest.approx(math.sqrt(r0 * r1))
    assert cost.default_rate(i0 / 10) == r0
    assert cost.default_rate(table[-1][0] * 10) == table[-1][1]


def test_quasi_static_runs_are_estimated_cheaper_than_fast_ones():
    model = cost.RateModel()
    assert model(fake_run("critical", 5e-4)) < model(fake_run("critical", 5e-3)) / 3


def test_large_packings_cost_more_per_grain_step():
    model = cost.RateModel()
    small, large = model(fake_run("systems", 5e-3, 1000)), model(fake_run("systems", 5e-3, 5000))
    assert large / small == pytest.approx(5 ** cost.SIZE_EXPONENT)
    assert model(fake_run("systems", 5e-3, 200)) == small


def test_a_looser_impulse_tolerance_is_estimated_cheaper():
    model = cost.RateModel()
    default = fake_run("critical", 5e-3)
    loose = fake_run("critical", 5e-3)
    loose.config["numerics"] = {"stopping_rule": "impulse", "tolerance": 3e-3, **FIXED}
    stress = fake_run("critical", 5e-3)
    stress.config["numerics"] = {"stopping_rule": "stress", **FIXED}
    assert model(loose) == pytest.approx(model(default) * 3 ** -cost.LOOSER_TOLERANCE_EXPONENT)
    assert model(loose) < model(default) == model(stress)


def test_the_strain_step_tolerance_makes_slow_shear_costlier():
    """At I = 5e-4 the shear steps run at a tolerance of 1e-4 (simconfig
    follows the simulator's rule): 10**0.9 times the table's cost per shear
    step, the preparation at the table's."""
    from pipeline.run import simconfig
    slow = fake_run("critical", 5e-4, numerics={"preparation_time": 0.0})
    assert simconfig.shear_tolerance(slow.config) == pytest.approx(1e-4)
    assert simconfig.shear_tolerance(fake_run("c", 5e-3, numerics={}).config) == 1e-3
    assert simconfig.shear_tolerance(fake_run("c", 5e-2, numerics={}).config) == 1e-3
    assert simconfig.shear_tolerance(fake_run("c", 5e-4).config) == 1e-3  # fixed
    fixed = fake_run("critical", 5e-4, numerics={"preparation_time": 0.0, **FIXED})
    model = cost.RateModel()
    assert model(slow) == pytest.approx(model(fixed) * 10 ** cost.TIGHTER_TOLERANCE_EXPONENT)
    prepared = fake_run("critical", 5e-4, numerics={})  # 100 t0 of preparation at 1e-3
    assert model(fixed) < model(prepared) < model(slow)


def test_a_longer_step_costs_more_per_step_and_less_per_strain():
    """A step of 0.1 t0 is estimated at 2**LONGER_STEP_EXPONENT times the
    table's (measured at 0.05 t0), and half as many are needed."""
    from pipeline.run import simconfig
    model = cost.RateModel()
    table = fake_run("inertia", 5e-3)
    longer = fake_run("inertia", 5e-3, numerics={**FIXED, "dt_scale": 0.1})
    assert model(longer) == pytest.approx(model(table) * 2 ** cost.LONGER_STEP_EXPONENT)
    assert (model(longer) * simconfig.estimated_cost(longer.config)
            < 0.7 * model(table) * simconfig.estimated_cost(table.config))
    # A shorter one (at a fixed tolerance, which would otherwise tighten)
    # is costed as the table.
    shorter = fake_run("inertia", 5e-3, numerics={**FIXED, "dt_scale": 0.01})
    assert model(shorter) == pytest.approx(model(table))


def test_a_measured_run_sets_the_rate_of_its_neighbours_in_its_set(tmp_path):
    measured = fake_run("critical", 1e-3)
    from pipeline.run import simconfig
    wall = 2.0 * cost.default_rate(1e-3) * simconfig.estimated_cost(measured.config)
    model = cost.RateModel([finished(tmp_path, measured, wall)])
    # Twice the default where it was measured, and twice the default's shape elsewhere.
    assert model(fake_run("critical", 1e-3)) == pytest.approx(2.0 * cost.default_rate(1e-3))
    assert model(fake_run("critical", 5e-3)) == pytest.approx(2.0 * cost.default_rate(5e-3))
    assert "measured on 1" in model.source


def test_the_same_set_is_preferred_over_a_nearer_run_of_another_set(tmp_path):
    from pipeline.run import simconfig
    near = fake_run("inertia", 2e-3)
    same_set = fake_run("systems", 1e-2)
    runs = [finished(tmp_path, near, 5 * cost.default_rate(2e-3) * simconfig.estimated_cost(near.config)),
            finished(tmp_path, same_set,
                     cost.default_rate(1e-2) * simconfig.estimated_cost(same_set.config))]
    model = cost.RateModel(runs)
    assert model(fake_run("systems", 2e-3)) == pytest.approx(cost.default_rate(2e-3))
    assert model(fake_run("friction", 2e-3)) == pytest.approx(5 * cost.default_rate(2e-3))


def test_an_unreadable_summary_is_left_out(tmp_path):
    run = fake_run("critical", 1e-3)
    folder = tmp_path / "broken"
    folder.mkdir()
    (folder / "summary.json").write_text("{not json")
    model = cost.RateModel([(run, types.SimpleNamespace(final=folder))])
    assert model.measured == []
    assert model(run) == cost.default_rate(1e-3)


def test_friction_scales_the_cost_of_a_step_as_measured():
    """The table's friction costs the table; others its measured factors,
    linear in between and constant beyond the measured range."""
    model = cost.RateModel()
    table = model(fake_run("friction", 5e-3))
    assert table == pytest.approx(cost.default_rate(5e-3))
    for mu, factor in cost.FRICTION_FACTOR_BY_MU:
        assert model(fake_run("friction", 5e-3, contact={"friction": mu})) == pytest.approx(
            factor * table)
    (m0, f0), (m1, f1) = cost.FRICTION_FACTOR_BY_MU[-2:]
    halfway = model(fake_run("friction", 5e-3, contact={"friction": (m0 + m1) / 2}))
    assert halfway == pytest.approx((f0 + f1) / 2 * table)
    beyond = model(fake_run("friction", 5e-3, contact={"friction": 2 * m1}))
    assert beyond == pytest.approx(f1 * table)
    # The measured sweep: more friction costs more above mu = 0.2.
    assert model(fake_run("friction", 5e-3, contact={"friction": 0.5})) > 1.5 * table


def test_a_two_material_cell_is_costed_by_the_heights_of_its_materials():
    model = cost.RateModel()

    def rate(contact):
        return model(fake_run("systems", 5e-4, contact=contact))

    lower, upper = rate({"friction": 0.1}), rate({"friction": 0.5})
    cell = rate({"friction": 0.1, "friction_upper": 0.5, "interface": 0.7})
    assert cell == pytest.approx(0.7 * lower + 0.3 * upper)
    assert rate({"friction": 0.5, "friction_upper": 0.5, "interface": 0.3}) == pytest.approx(upper)
