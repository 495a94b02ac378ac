"""Fig. 10: γ(y)/γ_glob of systems A (circles) and B (squares): same pair of
frictions, different interface positions (double vertical lines).  Fits and
symbols as in Fig. 9."""
from __future__ import annotations

from .common import Context, save
from .fig09_shear_profile_AC import plot_profiles

NAME = "fig10_shear_profile_AB"


def plot(ctx: Context, out_dir):
    fig = plot_profiles(ctx, ("A", "B"), ("o", "s"))
    return save(fig, out_dir, NAME)
