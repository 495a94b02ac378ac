"""Fig. 4: normal-stress ratios σ_xx/σ_yy (open) and σ_zz/σ_yy (closed)
against I; circles joined = shear-rate series, squares = random runs."""
from __future__ import annotations

import numpy as np

from .common import COLOR, LABEL, Context, errorbar, legend_clear_of, log_limits, new_figure, save
from .fig02_solid_fraction_vs_inertia import split_kinds

NAME = "fig04_normal_stress_vs_inertia"


def plot(ctx: Context, out_dir):
    series, random = split_kinds(ctx.tables.inertia)
    fig = new_figure()
    ax = fig.add_subplot(111)
    ax.set_xscale("log")
    handles = []
    for col, key, label in (("sxx_syy", "xx", LABEL["sxx_syy"]),
                            ("szz_syy", "zz", LABEL["szz_syy"])):
        color = COLOR[key]
        face = "white" if key == "xx" else color
        I, v = series.get("inertia"), series.get(col)
        ok = np.isfinite(I) & np.isfinite(v) & (I > 0)
        ax.plot(I[ok], v[ok], "-", color=color, lw=0.8, zorder=1)
        h1 = errorbar(ax, I, v, series.err(col), marker="o", color=color,
                      markerfacecolor=face, label=f"{label}, series", zorder=3)
        h2 = errorbar(ax, random.get("inertia"), random.get(col), random.err(col),
                      marker="s", markersize=4, color=color, markerfacecolor=face,
                      label=f"{label}, random", zorder=4)
        handles += [h1, h2]
    lim = log_limits(ctx.tables.inertia.get("inertia"), pad=1.5)
    if lim:
        ax.set_xlim(*lim)
    ax.set_xlabel(LABEL["inertia"])
    ax.set_ylabel(LABEL["stress_ratio"])
    legend_clear_of(ax, handles=handles)
    return save(fig, out_dir, NAME)
