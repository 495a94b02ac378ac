"""The frames of a run's trajectory.xyz (extended XYZ, README "Output folder").

Each frame is the grain count, a comment line with the sheared lattice
``Lattice="Lx 0 0 δx Ly 0 0 0 Lz"``, ``Properties=...`` and ``Strain=...``,
then one line per grain.  The simulator writes a frame every
``output.snapshot_strain`` of the steady state (the first at the end of the
transient) and always the final one, so with ``snapshot_strain = 0`` a run
has one frame.  Q6 histories (ordering.py) and the half-window profiles
(steadiness.py) read them here.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np


class FrameError(ValueError):
    pass


@dataclass
class Frame:
    lattice: np.ndarray        # 3x3, the lattice vectors as rows
    strain: float              # the run's strain at this frame (NaN if not given)
    columns: dict              # property name -> (first column, width, type letter)
    data: np.ndarray           # grains x columns, as float (the species column is NaN)

    def column(self, name):
        if name not in self.columns:
            raise FrameError(f"frame without '{name}'")
        at, width, _ = self.columns[name]
        block = self.data[:, at: at + width]
        return block[:, 0] if width == 1 else block

    @property
    def positions(self):
        return self.column("pos")

    @property
    def radii(self):
        return self.column("radius")


def property_columns(header):
    """{name: (first column, width, type: R, I, S or L)} of the Properties= of a frame's comment line."""
    match = re.search(r"Properties=(\S+)", header)
    if not match:
        raise FrameError("frame without Properties")
    fields = match.group(1).split(":")
    columns, at = {}, 0
    for name, kind, width in zip(fields[0::3], fields[1::3], fields[2::3]):
        columns[name] = (at, int(width), kind)
        at += int(width)
    for needed in ("pos", "radius"):
        if needed not in columns:
            raise FrameError(f"frame without '{needed}'")
    return columns


def _frame(header, rows):
    match = re.search(r'Lattice="([^"]*)"', header)
    if not match:
        raise FrameError("frame without a Lattice")
    lattice = np.array([float(v) for v in match.group(1).split()]).reshape(3, 3)
    strain = re.search(r"(?:^|\s)Strain=(\S+)", header)
    columns = property_columns(header)
    # string columns (the species) become NaN; every other column is a number
    words = {c for first, width, kind in columns.values() if kind == "S"
             for c in range(first, first + width)}
    data = np.array([[math.nan if i in words else float(v) for i, v in enumerate(r.split())]
                     for r in rows], float).reshape(len(rows), -1)
    return Frame(lattice=lattice, strain=float(strain.group(1)) if strain else math.nan,
                 columns=columns, data=data)


def read_frames(path):
    """Every frame of an extended-XYZ file, in order (FrameError if none or
    if the last one is cut short)."""
    lines = open(path).read().splitlines()
    at, frames = 0, []
    while at < len(lines):
        try:
            count = int(lines[at])
        except ValueError:
            raise FrameError(f"{path}: line {at + 1} is not a grain count") from None
        if at + 2 + count > len(lines):
            raise FrameError(f"{path}: last frame is cut short")
        try:
            frames.append(_frame(lines[at + 1], lines[at + 2: at + 2 + count]))
        except FrameError as error:
            raise FrameError(f"{path}: {error}") from None
        at += 2 + count
    if not frames:
        raise FrameError(f"{path}: no frame")
    return frames
