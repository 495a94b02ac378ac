"""Fig. 6: effective friction μ_eff against the contact friction μ; circles
polydisperse, squares monodisperse; crosses: μ_crit from the I → 0 fits."""
from __future__ import annotations

from .common import LABEL, Context, save
from .fig05_solid_fraction_vs_friction import plot_vs_friction

NAME = "fig06_effective_friction_vs_friction"


def plot(ctx: Context, out_dir):
    fig = plot_vs_friction(ctx, "mu_eff", "mu_crit", LABEL["mu_eff"], "lower right")
    return save(fig, out_dir, NAME)
