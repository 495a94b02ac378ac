"""Φ(y) and γ̇(y)/γ̇ of every frame of a system run: the layer history.

profile.csv holds the layer profile averaged over the whole window, so it
cannot say whether the profile still moves.  The frames the systems write
through their window (output.snapshot_strain, trajectory.xyz) can: each is
cut into the simulator's layers and measured as the simulator measures its
profile (sim/src/observables.cpp), instantaneously instead of averaged over
every step:

  Φ_l   exact sphere–slab volumes of the layer over its volume Lx h Lz;
  u_l   mass-weighted mean v_x of the grains whose centre is in layer l,
        over v_shear = 2 γ̇ Ly (the frame's Ly);
  γ̇_l/γ̇ = (u_{l+1} − u_{l−1}) / (2/L), periodic, the image above moving
        one v_shear faster.

steadiness.py splits the history into the window's halves.
"""
from __future__ import annotations

import math

import numpy as np

from .frames import read_frames

# the columns of tables/layer_history_<system>.csv (one row per frame and layer)
COLUMNS = ("strain", "layer", "y_frac", "phi", "shear_rate_ratio")


def sphere_slab_volume(r, a, b):
    """Volume of the spheres of radius r between heights a < b of their centres."""
    lo, hi = np.maximum(a, -r), np.minimum(b, r)
    F = lambda h: r * r * h - h ** 3 / 3.0       # noqa: E731 (the antiderivative)
    return np.where(hi > lo, math.pi * (F(hi) - F(lo)), 0.0)


def frame_layers(frame, layers, shear_rate):
    """(Φ_l, γ̇_l/γ̇) of one frame, each an array over the layers."""
    Lx, Ly, Lz = frame.lattice[0, 0], frame.lattice[1, 1], frame.lattice[2, 2]
    y = np.mod(frame.positions[:, 1], Ly)
    r = frame.radii
    h = Ly / layers
    own = np.minimum((y / h).astype(int), layers - 1)
    mass = frame.column("masses") if "masses" in frame.columns else r ** 3
    vx = frame.column("velo")[:, 0]
    momentum = np.bincount(own, mass * vx, layers)
    total = np.bincount(own, mass, layers)
    u = np.where(total > 0, momentum / np.where(total > 0, total, 1.0), np.nan)
    u /= 2.0 * shear_rate * Ly
    up, down = np.roll(u, -1), np.roll(u, 1)
    up[-1] += 1.0
    down[0] -= 1.0
    ratio = (up - down) * layers / 2.0
    phi = np.zeros(layers)
    first = np.floor((y - r) / h).astype(int)
    for q in range(int(math.ceil(2 * r.max() / h)) + 2):
        slab = first + q
        volume = sphere_slab_volume(r, slab * h - y, (slab + 1) * h - y)
        phi += np.bincount(np.mod(slab, layers), volume, layers)
    return phi / (Lx * h * Lz), ratio


def history(trajectory_path, layers, shear_rate, from_strain):
    """Rows (COLUMNS) of every frame at or after ``from_strain`` (the end of
    the transient); a frame at the strain of the one before it (the final
    frame written again at the last sample) counts once."""
    rows, last = [], -math.inf
    for frame in read_frames(trajectory_path):
        if frame.strain < from_strain - 1e-9 or frame.strain - last < 1e-6:
            continue
        last = frame.strain
        phi, ratio = frame_layers(frame, layers, shear_rate)
        rows += [{"strain": frame.strain, "layer": l, "y_frac": (l + 0.5) / layers,
                  "phi": phi[l], "shear_rate_ratio": ratio[l]} for l in range(layers)]
    return rows
