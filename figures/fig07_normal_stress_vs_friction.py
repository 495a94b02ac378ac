"""Fig. 7: normal-stress ratios against the contact friction μ: open
symbols σ_xx/σ_yy, closed σ_zz/σ_yy; circles polydisperse, squares
monodisperse."""
from __future__ import annotations

from matplotlib.lines import Line2D

from .common import (COLOR, LABEL, LEGEND_LOCS, Context, errorbar, legend_clear_of,
                     new_figure, save)
from .fig05_solid_fraction_vs_friction import dispersity_tables

NAME = "fig07_normal_stress_vs_friction"


def plot(ctx: Context, out_dir):
    groups = dispersity_tables(ctx.tables.friction)
    fig = new_figure()
    ax = fig.add_subplot(111)
    for d, marker in (("poly", "o"), ("mono", "s")):
        tab = groups[d]
        for col in ("sxx_syy", "szz_syy"):
            face = "white" if col == "sxx_syy" else COLOR[d]
            errorbar(ax, tab.get("friction"), tab.get(col), tab.err(col),
                     marker=marker, color=COLOR[d], markerfacecolor=face,
                     markersize=4.5 if marker == "o" else 4, zorder=3)
    ax.axhline(1.0, color=COLOR["guide"], ls=":", lw=0.7, zorder=0)
    k = dict(linestyle="none", markersize=4.5)
    handles = [Line2D([], [], marker="o", color="0.2", markerfacecolor="white",
                      label=LABEL["sxx_syy"], **k),
               Line2D([], [], marker="o", color="0.2", markerfacecolor="0.2",
                      label=LABEL["szz_syy"], **k),
               Line2D([], [], marker="o", color=COLOR["poly"], markerfacecolor="white",
                      label="polydisperse", **k),
               Line2D([], [], marker="s", color=COLOR["mono"], markerfacecolor="white",
                      label="monodisperse", **k)]
    ax.set_xlabel(LABEL["friction"])
    ax.set_ylabel(LABEL["stress_ratio"])
    legend_clear_of(ax, handles=handles, locs=["center right"] + [l for l in LEGEND_LOCS if l != "center right"])
    return save(fig, out_dir, NAME)
