"""The contacts written with a frame are the forces of that step: their
Σ b⊗f / V, plus the kinetic stress of the frame's velocities, is the stress
in timeseries.csv at the same moment.

The run has one time step per sample (frames_run.toml), so a
timeseries row is the stress of one step, not an average. b is built here
from the frame's positions, the contact's image and the frame's Lattice
vectors, independently of the simulator's branch vectors; the frame holds the
positions after the step, the stress the branch vectors before it, which
differ by dt·v_rel (measured: stresses agree to 7e-4 p).
"""
import tomllib

import numpy as np
import pytest

import ase.io as ase_io  # python3-ase (Makefile DEB_PACKAGES); never skipped

from conftest import FRAMES_CONFIG

CONFIG = tomllib.loads(FRAMES_CONFIG)
PRESSURE = CONFIG["drive"].get("pressure", 1.0)
TOLERANCE = 2e-3 * PRESSURE  # dropping one contact of ~200 changes σ by ~5e-3 p
LAYERS = CONFIG["output"]["layers"]  # streaming velocity of the kinetic part
FRICTION = CONFIG["contact"]["friction"]
COMPONENTS = {"sxx": (0, 0), "syy": (1, 1), "szz": (2, 2), "sxy": (0, 1), "sxz": (0, 2),
              "syz": (1, 2)}


def frame_stress(atoms, contacts, density=1.0):
    cell = atoms.cell.array
    volume = abs(np.linalg.det(cell))
    x = atoms.positions
    i, j = contacts["i"].astype(int), contacts["j"].astype(int)
    images = np.column_stack([contacts["kx"], contacts["ky"], contacts["kz"]]) @ cell
    b = x[i] - x[j] - images
    f = np.column_stack([contacts["fx"], contacts["fy"], contacts["fz"]])
    contact_part = b.T @ f / volume
    mass = density * 4.0 / 3.0 * np.pi * atoms.arrays["radius"] ** 3
    dv = atoms.arrays["velo"].copy()
    layer = np.floor(x[:, 1] / cell[1, 1] * LAYERS).astype(int) % LAYERS
    for q in range(LAYERS):
        sel = layer == q
        dv[sel, 0] -= np.average(dv[sel, 0], weights=mass[sel])
    kinetic_part = (mass[:, None] * dv).T @ dv / volume
    return contact_part + kinetic_part, b


def test_contact_forces_sum_to_the_stress_of_the_step(frames_run):
    frames = ase_io.read(frames_run / "trajectory.xyz", index=":", format="extxyz")
    table = np.genfromtxt(frames_run / "contacts.csv", delimiter=",", names=True)
    series = np.genfromtxt(frames_run / "timeseries.csv", delimiter=",", names=True)
    assert len(frames) > 3
    for k, atoms in enumerate(frames):
        rows = table[table["frame"] == k]
        row = series[np.argmin(abs(series["t"] - atoms.info["Time"]))]
        assert row["t"] == pytest.approx(atoms.info["Time"], rel=1e-9)
        assert row["contacts"] == len(rows)  # every force-carrying contact, once
        sigma, b = frame_stress(atoms, rows)
        # branch vectors join touching grains: |b| = r_i + r_j up to the gap
        radius = atoms.arrays["radius"]
        touch = radius[rows["i"].astype(int)] + radius[rows["j"].astype(int)]
        assert np.abs(np.linalg.norm(b, axis=1) - touch).max() < 0.05
        for name, (a, c) in COMPONENTS.items():
            mine = 0.5 * (sigma[a, c] + sigma[c, a])
            assert mine == pytest.approx(row[name], abs=TOLERANCE), (k, name)
        # Coulomb: the tangential force stays inside the cone
        assert (rows["ft"] <= FRICTION * rows["fn"] * (1 + 1e-6) + 1e-9).all()
