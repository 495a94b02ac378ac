"""Is a sheared packing still disordered? The global bond-order parameter Q6.

Monodisperse spheres in a small periodic cell can crystallise under slow
shear (paper/sections/discussion.tex, "Ordering of the monodisperse cells"):
the solid fraction then climbs towards 0.64 and μ_eff drops by several
hundredths, which says nothing about the disordered flow the critical values
describe. Q6 (Steinhardt, Nelson and Ronchetti 1983) over the bonds of the
final configuration tells the two apart:

    Q6 = sqrt(4π/13 Σ_m |<Y_6m(b)>|²),   <.> over all bonds b,

a bond being a pair closer than NEIGHBOUR_FACTOR × (r_i + r_j). A dense
random packing gives ~1/sqrt(bonds) (0.03–0.09 for the 400-grain cells of
the quick profile), fcc 0.575 and hcp 0.485; the quick profile's two ordered
runs of 2026-12-18 had 0.37 and 0.42. ORDERED_Q6 sits between.

The final frame of trajectory.xyz (extended XYZ) carries the sheared
lattice: a1 = (Lx, 0, 0), a2 = (Lees–Edwards offset, Ly, 0), a3 = (0, 0, Lz),
so images across y are found as the lattice says, not by a plain box.
"""
import math
import re

import numpy as np
from scipy.spatial import cKDTree
from scipy.special import lpmv

NEIGHBOUR_FACTOR = 1.2   # bond: centre distance below 1.2 (r_i + r_j)
ORDERED_Q6 = 0.2         # above: the run counts as ordered (see the docstring)
L = 6


class OrderingError(ValueError):
    pass


def read_final_frame(path):
    """(lattice 3x3 with the vectors as rows, positions N x 3, radii N) of
    the last frame of an extended-XYZ file written by the simulator."""
    lines = open(path).read().splitlines()
    at, last = 0, None
    while at < len(lines):
        try:
            count = int(lines[at])
        except ValueError:
            raise OrderingError(f"{path}: line {at + 1} is not a grain count") from None
        if at + 2 + count > len(lines):
            raise OrderingError(f"{path}: last frame is cut short")
        last = (lines[at + 1], lines[at + 2: at + 2 + count])
        at += 2 + count
    if last is None:
        raise OrderingError(f"{path}: no frame")
    header, rows = last
    match = re.search(r'Lattice="([^"]*)"', header)
    if not match:
        raise OrderingError(f"{path}: frame without a Lattice")
    lattice = np.array([float(v) for v in match.group(1).split()]).reshape(3, 3)
    columns = _property_columns(header)
    data = np.array([r.split() for r in rows])
    positions = data[:, columns["pos"]: columns["pos"] + 3].astype(float)
    radii = data[:, columns["radius"]].astype(float)
    return lattice, positions, radii


def _property_columns(header):
    """Column of the first value of each property named in Properties=."""
    match = re.search(r"Properties=(\S+)", header)
    if not match:
        raise OrderingError("frame without Properties")
    fields = match.group(1).split(":")
    columns, at = {}, 0
    for name, _, width in zip(fields[0::3], fields[1::3], fields[2::3]):
        columns[name] = at
        at += int(width)
    for needed in ("pos", "radius"):
        if needed not in columns:
            raise OrderingError(f"frame without '{needed}'")
    return columns


def bonds(lattice, positions, radii, factor=NEIGHBOUR_FACTOR):
    """Bond vectors (one per ordered pair i -> image of j) of a Lees–Edwards cell.

    x and z are periodic; the images across y are the cell shifted by ±a2,
    whose x offset is wrapped back into the box, so a KD-tree periodic in x
    and z over three copies (shifted by -a2, 0, +a2) finds every neighbour.
    """
    Lx, Lz = lattice[0, 0], lattice[2, 2]
    offset, Ly = lattice[1, 0], lattice[1, 1]
    if not (Lx > 0 and Ly > 0 and Lz > 0):
        raise OrderingError("box lengths must be positive")
    base = positions.copy()
    base[:, 0] %= Lx
    base[:, 2] %= Lz
    copies = []
    for k in (-1, 0, 1):
        shifted = base.copy()
        shifted[:, 0] = (shifted[:, 0] + k * offset) % Lx
        shifted[:, 1] += k * Ly + Ly   # keep y positive for the tree
        copies.append(shifted)
    extended = np.vstack(copies)
    owner = np.tile(np.arange(len(base)), 3)
    # y is not periodic in the tree: a box much longer than three cells.
    tree = cKDTree(extended, boxsize=[Lx, 1e6 * (Ly + 1.0), Lz])
    centres = base.copy()
    centres[:, 1] += Ly
    reach = factor * 2.0 * radii.max()
    vectors = []
    for i, neighbours in enumerate(tree.query_ball_point(centres, reach)):
        for n in neighbours:
            j = owner[n]
            if n == i + len(base):   # the grain itself (middle copy)
                continue
            d = extended[n] - centres[i]
            d[0] -= Lx * np.round(d[0] / Lx)
            d[2] -= Lz * np.round(d[2] / Lz)
            if np.dot(d, d) < (factor * (radii[i] + radii[j])) ** 2:
                vectors.append(d)
    return np.array(vectors).reshape(-1, 3)


def q6(bond_vectors):
    """Global Q6 of a set of bond vectors (0 for none)."""
    if len(bond_vectors) == 0:
        return 0.0
    r = np.linalg.norm(bond_vectors, axis=1)
    cos_polar = np.clip(bond_vectors[:, 2] / r, -1.0, 1.0)
    azimuth = np.arctan2(bond_vectors[:, 1], bond_vectors[:, 0])
    total = 0.0
    for m in range(0, L + 1):
        norm = math.sqrt((2 * L + 1) / (4 * math.pi)
                         * math.factorial(L - m) / math.factorial(L + m))
        y = norm * lpmv(m, L, cos_polar) * np.exp(1j * m * azimuth)
        weight = 1.0 if m == 0 else 2.0   # |q_-m| = |q_m| for real bonds
        total += weight * abs(y.mean()) ** 2
    return math.sqrt(4 * math.pi / (2 * L + 1) * total)


def final_frame_q6(trajectory_path):
    """Q6 of the final configuration of a run (trajectory.xyz)."""
    lattice, positions, radii = read_final_frame(trajectory_path)
    return q6(bonds(lattice, positions, radii))


def is_ordered(value):
    return value is not None and math.isfinite(value) and value > ORDERED_Q6
