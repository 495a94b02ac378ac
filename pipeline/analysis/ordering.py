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

import numpy as np
from scipy.spatial import cKDTree
from scipy.special import lpmv

from . import frames

NEIGHBOUR_FACTOR = 1.2   # bond: centre distance below 1.2 (r_i + r_j)
ORDERED_Q6 = 0.2         # above: the run counts as ordered (see the docstring)
# The cut with a margin below it: the μ = 0.2 critical run at I = 4e-3 of an
# earlier quick profile ended at Q6 = 0.190, just under the cut, with Φ and
# μ_eff already off the disordered branch (issue 30).  A run whose Q6 passes
# ORDERED_Q6 − ORDER_MARGIN in any frame of its averaging window is "near the
# cut": not trusted as disordered, left out of the critical fits like an
# ordered one, and reported as such.  Random packings of the quick profile's
# 400-1200 grains stay at 0.03-0.12 in every frame, so the margin costs no
# disordered run.
ORDER_MARGIN = 0.05
NEAR_CUT_Q6 = ORDERED_Q6 - ORDER_MARGIN
L = 6
# the states of a run's Q6 history, from the peak over its frames
DISORDERED, NEAR_CUT, ORDERED = "disordered", "near_cut", "ordered"


OrderingError = frames.FrameError


def read_final_frame(path):
    """(lattice 3x3 with the vectors as rows, positions N x 3, radii N) of
    the last frame of an extended-XYZ file written by the simulator."""
    last = frames.read_frames(path)[-1]
    return last.lattice, last.positions, last.radii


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
    found = tree.query_ball_point(centres, reach)
    i = np.repeat(np.arange(len(base)), [len(n) for n in found])
    n = np.fromiter((k for ns in found for k in ns), int, count=i.size)
    keep = n != i + len(base)            # not the grain itself (middle copy)
    i, n = i[keep], n[keep]
    d = extended[n] - centres[i]
    d[:, 0] -= Lx * np.round(d[:, 0] / Lx)
    d[:, 2] -= Lz * np.round(d[:, 2] / Lz)
    touching = np.einsum("ij,ij->i", d, d) < (factor * (radii[i] + radii[owner[n]])) ** 2
    return d[touching].reshape(-1, 3)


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


def frame_q6(frame):
    return q6(bonds(frame.lattice, frame.positions, frame.radii))


def final_frame_q6(trajectory_path):
    """Q6 of the final configuration of a run (trajectory.xyz)."""
    lattice, positions, radii = read_final_frame(trajectory_path)
    return q6(bonds(lattice, positions, radii))


def q6_history(trajectory_path):
    """[(strain, Q6)] of every frame of trajectory.xyz: the frames of the
    averaging window (output.snapshot_strain) and the final one."""
    return [(frame.strain, frame_q6(frame)) for frame in frames.read_frames(trajectory_path)]


def state_of_history(values):
    """DISORDERED, NEAR_CUT or ORDERED from the peak Q6 over the frames: a run
    that crosses the cut at any frame (late, or melting again before its end)
    did not flow disordered over the whole window its averages cover."""
    values = [v for v in values if v is not None and math.isfinite(v)]
    if not values:
        return None
    peak = max(values)
    if peak > ORDERED_Q6:
        return ORDERED
    return NEAR_CUT if peak > NEAR_CUT_Q6 else DISORDERED


def is_ordered(value):
    return value is not None and math.isfinite(value) and value > ORDERED_Q6


def is_trusted_disordered(state):
    """A run the critical fits may use: its history never came near the cut
    (a run without a history, state None, is kept, as before)."""
    return state in (None, "", DISORDERED)
