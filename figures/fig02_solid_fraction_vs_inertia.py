"""Fig. 2: solid fraction Φ against the inertia number I.

Circles joined by a line: the shear-rate series (only γ̇ varied); squares:
runs with density, pressure and time step changed at random.  Inset:
Φ_crit − Φ(I) on log–log axes with the slope-1 line of the small-I linear
fit (Φ_crit and the slope from critical.json, inertia sweep).

``plot_vs_inertia`` is shared with Fig. 3.
"""
from __future__ import annotations


import numpy as np

from .common import (COLOR, LABEL, LEGEND_LOCS, Context, emptiest_inset,
                     errorbar, finite, legend_clear_of, log_limits, mean_and_err,
                     new_figure, save)

NAME = "fig02_solid_fraction_vs_inertia"
# inset positions (axes fraction) to choose from: the four corners
INSET_RECTS = ([0.14, 0.14, 0.4, 0.4], [0.14, 0.53, 0.4, 0.4],
               [0.57, 0.14, 0.4, 0.4], [0.57, 0.53, 0.4, 0.4])


def split_kinds(table):
    kinds = np.char.strip(table["kind"].astype(str))
    series = table.where(kinds == "series").sorted_by("inertia")
    random = table.where(kinds != "series")
    return series, random


def guide_amplitude(slope, slope_err, I, dev, err):
    """Prefactor c of the slope-1 guide c·I: the fitted small-I slope if it
    is well determined (relative error < 30 %), otherwise the geometric mean
    of dev/I over the smaller-I half of the significant (dev > 2 err) points."""
    if finite(slope) and slope != 0 and finite(slope_err) and abs(slope_err) < 0.3 * abs(slope):
        return abs(slope)
    sig = ~(np.isfinite(err) & (err > 0)) | (dev > 2 * err)
    I, dev = (I[sig], dev[sig]) if sig.any() else (I, dev)
    order = np.argsort(I)
    half = order[: max(1, (len(order) + 1) // 2)]
    return float(np.exp(np.median(np.log(dev[half] / I[half]))))


def plot_vs_inertia(ctx: Context, column, crit_key, slope_key, ylabel,
                    inset_ylabel, deviation_sign, inset_rect, legend_loc,
                    crit_label, headroom=0.0):
    """Main panel value(I) and log–log inset of sign·(value − crit)."""
    tab = ctx.tables.inertia
    series, random = split_kinds(tab)
    sweep = ctx.values["inertia_sweep"]
    crit, crit_err = mean_and_err(sweep.get(crit_key))
    slope, slope_err = mean_and_err(sweep.get(slope_key))

    fig = new_figure()
    ax = fig.add_subplot(111)
    ax.set_xscale("log")
    I_s, I_r = series.get("inertia"), random.get("inertia")
    line = series.get(column)
    ok = np.isfinite(I_s) & np.isfinite(line) & (I_s > 0)
    ax.plot(I_s[ok], line[ok], "-", color=COLOR["series"], lw=0.8, zorder=1)
    errorbar(ax, I_s, series.get(column), series.err(column), marker="o",
             color=COLOR["series"], markerfacecolor="white", label="shear-rate series",
             zorder=3)
    errorbar(ax, I_r, random.get(column), random.err(column), marker="s",
             color=COLOR["random"], markerfacecolor="white", markersize=4,
             label=r"random $\rho$, $p$, $\Delta t$", zorder=4)
    if finite(crit):
        ax.axhline(crit, color=COLOR["guide"], ls=":", lw=0.8, zorder=0,
                   label=crit_label)
    lim = log_limits(np.concatenate([I_s, I_r]), pad=1.5)
    if lim:
        ax.set_xlim(*lim)
    ax.set_xlabel(LABEL["inertia"])
    ax.set_ylabel(ylabel)
    if headroom:
        # room for the legend: above the data (> 0) or below it (< 0)
        lo, hi = ax.get_ylim()
        if headroom > 0:
            ax.set_ylim(lo, hi + headroom * (hi - lo))
        else:
            ax.set_ylim(lo + headroom * (hi - lo), hi)
    # --- inset: deviation from the critical value --------------------------
    # the preferred corner first; another one if the data would be covered
    candidates = [inset_rect] + [r for r in INSET_RECTS if r != inset_rect]
    rect = emptiest_inset(ax, candidates)
    x0, y0, w, h = rect
    inset_box = (x0 - 0.12, y0 - 0.12, x0 + w, y0 + h)
    legend_clear_of(ax, avoid=[inset_box],
                    locs=[legend_loc] + [l for l in LEGEND_LOCS if l != legend_loc])
    ins = ax.inset_axes(rect)
    ins.set_xscale("log")
    ins.set_yscale("log")
    all_dev = []
    for tbl, marker, color in ((series, "o", COLOR["series"]), (random, "s", COLOR["random"])):
        I = tbl.get("inertia")
        dev = deviation_sign * (tbl.get(column) - crit) if finite(crit) else np.full(len(tbl), np.nan)
        ok = np.isfinite(I) & np.isfinite(dev) & (I > 0) & (dev > 0)
        all_dev.append((I[ok], dev[ok], tbl.err(column)[ok]))
        errorbar(ins, I, dev, tbl.err(column), marker=marker, color=color,
                 markerfacecolor="white", markersize=3, elinewidth=0.4, capsize=0.8)
    I_pos, d_pos, e_pos = (np.concatenate([t[i] for t in all_dev]) for i in range(3))
    xl = log_limits(I_pos, pad=1.8)
    yl = log_limits(d_pos, pad=2.0)
    if xl and yl:
        ins.set_xlim(*xl)
        ins.set_ylim(*yl)
        amp = guide_amplitude(slope, slope_err, I_pos, d_pos, e_pos)
        xs = np.array(xl)
        ins.plot(xs, amp * xs, "-", color="k", lw=0.7, zorder=0)
        ins.text(0.95, 0.06, "slope 1", transform=ins.transAxes, ha="right",
                 va="bottom", fontsize=6.5)
    else:
        # nothing positive to show on log axes (e.g. no critical value)
        ins.remove()
        ctx.notes.append(f"{column}: log inset left out (no positive deviation)")
        return fig
    ins.set_xlabel(LABEL["inertia"], fontsize=7, labelpad=0.5)
    ins.set_ylabel(inset_ylabel, fontsize=7, labelpad=0.5)
    ins.tick_params(labelsize=6, which="both", pad=1.5)
    ins.minorticks_off()
    ctx.notes.append(f"{column}: {len(I_pos)} of {len(tab)} runs in the log inset "
                     "(non-positive deviations skipped)")
    return fig


def plot(ctx: Context, out_dir):
    fig = plot_vs_inertia(ctx, "phi", "phi_crit", "slope_phi", LABEL["phi"],
                          r"$\Phi_\mathrm{crit}-\Phi$", -1.0,
                          [0.14, 0.14, 0.4, 0.4], "upper right",
                          r"$\Phi_\mathrm{crit}$", headroom=0.3)
    return save(fig, out_dir, NAME)
