"""trajectory.xyz read by ASE (python3-ase), an independent extended-XYZ
reader: every frame, with the sheared cell, radii and velocities that the
simulator wrote elsewhere (timeseries.csv, snapshot.csv, summary.json), and
ASE's own masses and velocities (get_masses, get_velocities: from the
`masses` and `momenta` columns) equal to the grains' masses and to `velo`."""
import json
import math

import numpy as np
import pytest

import ase.io as ase_io  # python3-ase (Makefile DEB_PACKAGES); never skipped

from conftest import FRAMES_CONFIG, FRAMES_EXPECTED, run_simulator, xyz_frames

PRINTED = 1e-9  # relative: positions and cell are printed with 10 digits


@pytest.fixture(scope="module")
def frames(frames_run):
    return ase_io.read(frames_run / "trajectory.xyz", index=":", format="extxyz")


# The frames run at another density (its default is 1, where a mass written
# as the volume alone would pass) and with a final frame only.
DENSITY = 2.5
DENSE_CONFIG = FRAMES_CONFIG.replace("seed = 4\n", f"seed = 4\ndensity = {DENSITY}\n") \
    .replace("strain = 0.5\n", "strain = 0.2\n").replace("contacts = true\n", "")


@pytest.fixture(scope="module")
def dense_frames(tmp_path_factory):
    assert f"density = {DENSITY}" in DENSE_CONFIG and "strain = 0.2" in DENSE_CONFIG
    out = tmp_path_factory.mktemp("dense") / "run"
    result = run_simulator(DENSE_CONFIG, out)
    assert result.returncode == 0, result.stderr
    return ase_io.read(out / "trajectory.xyz", index=":", format="extxyz")


def grain_mass(atoms, density):
    """The simulator's mass of a solid sphere, from the written radius."""
    return density * 4.0 / 3.0 * math.pi * atoms.arrays["radius"] ** 3


@pytest.fixture(scope="module")
def timeseries(frames_run):
    return np.genfromtxt(frames_run / "timeseries.csv", delimiter=",", names=True)


def test_every_frame_is_read_in_order(frames):
    assert len(frames) == FRAMES_EXPECTED
    assert [a.info["Frame"] for a in frames] == list(range(FRAMES_EXPECTED))
    strains = np.array([a.info["Strain"] for a in frames])
    assert np.allclose(np.diff(strains), 0.05, atol=2e-4)  # one frame per 0.05, at sample ends
    assert strains[0] == pytest.approx(0.1, abs=2e-4)      # from the end of the transient
    assert all(len(a) == 120 and set(a.get_chemical_symbols()) == {"X"} for a in frames)
    assert all(a.pbc.all() for a in frames)


def test_columns_are_the_declared_properties(frames, frames_run):
    """ASE maps the columns by the Properties string; they must be the
    numbers written in the README's order."""
    for a, (time, x, r, v, w) in zip(frames, xyz_frames(frames_run), strict=True):
        assert a.info["Time"] == time
        assert np.array_equal(a.positions, x) and np.array_equal(a.arrays["radius"], r)
        assert np.array_equal(a.arrays["velo"], v) and np.array_equal(a.arrays["omega"], w)


def test_cell_is_the_sheared_box_of_that_step(frames, timeseries):
    for a in frames:
        row = timeseries[np.argmin(abs(timeseries["t"] - a.info["Time"]))]
        assert row["t"] == pytest.approx(a.info["Time"], rel=1e-9)
        assert row["gamma"] == pytest.approx(a.info["Strain"], rel=1e-8)
        cell = a.cell.array
        # a1 = (Lx, 0, 0); a2 = (offset, Ly, 0): the Lees-Edwards tilt; a3 = (0, 0, Lz)
        assert cell[0, 1:] == pytest.approx([0, 0]) and cell[2, :2] == pytest.approx([0, 0])
        assert cell[1, 0] == pytest.approx(a.info["Offset"], rel=PRINTED)
        assert 0 <= cell[1, 0] < cell[0, 0]
        assert cell[1, 1] == pytest.approx(row["Ly"], rel=PRINTED)  # one step per sample
        assert cell[1, 2] == 0
        # positions are those of the simulation box [0, Lx) x [0, Ly) x [0, Lz)
        box = np.diag(cell)
        assert (a.positions >= -PRINTED).all() and (a.positions < box * (1 + PRINTED)).all()


def test_final_frame_is_the_final_snapshot(frames, frames_run):
    last = frames[-1]
    summary = json.loads((frames_run / "summary.json").read_text())
    snap = np.genfromtxt(frames_run / "snapshot.csv", delimiter=",", names=True)
    assert last.info["Strain"] == pytest.approx(summary["strain"], rel=1e-9)
    Lx, Ly, Lz = summary["final_box"]
    assert np.diag(last.cell.array) == pytest.approx([Lx, Ly, Lz], rel=PRINTED)
    assert last.cell.array[1, 0] == pytest.approx(summary["shear_offset"], rel=PRINTED)
    xyz = np.column_stack([snap["x"], snap["y"], snap["z"]])
    assert last.positions == pytest.approx(xyz, rel=PRINTED, abs=1e-12)
    assert last.arrays["radius"] == pytest.approx(snap["radius"], rel=PRINTED)
    assert last.arrays["velo"][:, 0] == pytest.approx(snap["vx"], rel=1e-7, abs=1e-12)


def test_velocities_and_spins_are_per_grain_vectors(frames):
    for a in frames:
        v, w = a.arrays["velo"], a.arrays["omega"]
        assert v.shape == w.shape == (120, 3)
        # the imposed shear: v_x grows with y at about 2 shear_rate (v_shear / Ly)
        slope = np.polyfit(a.positions[:, 1], v[:, 0], 1)[0]
        assert 0.005 < slope < 0.04
        assert np.abs(w).max() > 0


@pytest.mark.parametrize("density", [1.0, DENSITY])
def test_ase_masses_and_velocities_are_the_grains(frames, dense_frames, density):
    """ASE's get_velocities() is momenta / masses (zero without them); both
    must give the written lab-frame velocity `velo` and the grain's own mass
    rho 4/3 pi r^3 (r printed with 10 digits: up to 1.5e-9 relative in r^3)."""
    run = frames if density == 1.0 else dense_frames
    assert len(run) >= 2
    for a in run:
        masses = a.get_masses()
        assert masses == pytest.approx(grain_mass(a, density), rel=2e-9)
        assert len(set(np.round(masses, 6))) > 10  # polydisperse: one mass per grain
        velo = a.arrays["velo"]
        assert np.abs(velo).max() > 0
        # velo is printed with 8 digits, momenta and masses with 12
        assert np.allclose(a.get_velocities(), velo, rtol=1e-7, atol=1e-14)
        assert np.allclose(a.get_momenta(), masses[:, None] * velo, rtol=1e-7, atol=1e-14)
        # ASE's kinetic energy, the translational part of the grains' energy
        assert a.get_kinetic_energy() == pytest.approx(
            0.5 * (masses * (velo ** 2).sum(axis=1)).sum(), rel=1e-7)
