"""Fig. 8: what a local μ_eff(I) rheology predicts for the two-material cell,
against what is observed.

(a) the cell: weaker material (μ_lo) below the interface, stronger (μ_up)
above, sheared by the Lees–Edwards images (they move at ±v_shear relative to
the box, γ̇ = v_shear/(2 Ly)); the arrows give the velocity ±v_shear/2 of the
planes y = Ly and y = 0 relative to the box centre, as in Fig. 1.  (b) the naive velocity profile: τ is uniform; if only the
lower material flows it carries the whole displacement, at I_lo = I_glob/
(y_int/Ly), so τ = μ_eff,lo(I_lo) from the homogeneous runs (μ_crit + slope·I,
critical.json); this τ stays below μ_crit,up, so the upper material is rigid.
(c) the corresponding strain profile γ(y)/γ_glob: Ly/y_int below, 0 above.
(d) the profile observed in system A, with its cos/cosh fits.
The geometry and numbers are those of system A.
"""
from __future__ import annotations

import numpy as np
from matplotlib.patches import FancyArrowPatch, Rectangle

from .common import COLOR, FIT_STYLE, Context, fmt_mu, new_figure, panel_label, save

NAME = "fig08_schematic_profiles"


def _interface_h(ax, yf):
    for d in (-0.008, 0.008):
        ax.axhline(yf + d, color="0.25", lw=0.6, zorder=0)


def plot(ctx: Context, out_dir, system="A"):
    naive = ctx.values["naive"]
    row = ctx.tables.system(system)
    yi = float(row["interface"])
    fig = new_figure(height_ratio=0.62)
    gs = fig.add_gridspec(1, 4, width_ratios=[1.0, 1, 1, 1], wspace=0.05)
    ax_a = fig.add_subplot(gs[0])
    axes = [fig.add_subplot(gs[i]) for i in (1, 2, 3)]
    for ax in axes[1:]:
        ax.sharey(axes[0])
        ax.tick_params(labelleft=False)

    # (a) sketch of the cell
    ax_a.set_xlim(-0.1, 1.1)
    ax_a.set_ylim(-0.28, 1.28)
    ax_a.axis("off")
    ax_a.add_patch(Rectangle((0, 0), 1, yi, fc="#cfe0f1", ec="none"))
    ax_a.add_patch(Rectangle((0, yi), 1, 1 - yi, fc="#f3c9c4", ec="none"))
    ax_a.add_patch(Rectangle((0, 0), 1, 1, fill=False, ec="k", lw=0.9))
    ax_a.plot([0, 1], [yi - 0.012] * 2, color="0.2", lw=0.6)
    ax_a.plot([0, 1], [yi + 0.012] * 2, color="0.2", lw=0.6)
    bb = dict(boxstyle="round,pad=0.12", fc="white", ec="none", alpha=0.9)
    ax_a.text(0.5, 0.5 * yi, rf"$\mu_\mathrm{{lo}}={fmt_mu(row['friction'])}$",
              ha="center", va="center", fontsize=7, bbox=bb)
    ax_a.text(0.5, 0.5 * (1 + yi), rf"$\mu_\mathrm{{up}}={fmt_mu(row['friction_upper'])}$",
              ha="center", va="center", fontsize=7, bbox=bb)
    for yy, sgn in ((1.1, 1), (-0.1, -1)):
        ax_a.add_patch(FancyArrowPatch((0.5 - 0.32 * sgn, yy), (0.5 + 0.32 * sgn, yy),
                                       arrowstyle="-|>", mutation_scale=8, lw=1.1,
                                       color="k"))
    ax_a.text(0.5, 1.16, r"$+v_\mathrm{shear}/2$", ha="center", va="bottom", fontsize=7)
    ax_a.text(0.5, -0.16, r"$-v_\mathrm{shear}/2$", ha="center", va="top", fontsize=7)
    panel_label(ax_a, "(a)", x=-0.05, y=1.0)

    # (b) naive velocity profile, v/v_shear centred on the box
    yy = np.linspace(0, 1, 401)
    v = np.where(yy < yi, yy / yi, 1.0) - 0.5
    ax_b, ax_c, ax_d = axes
    ax_b.plot(v, yy, color="k", lw=1.1)
    ax_b.set_xlim(-0.7, 0.7)
    ax_b.set_xlabel(r"$v_x/v_\mathrm{shear}$")
    ax_b.set_ylabel(r"$y/L_y$", labelpad=1)
    ax_b.set_ylim(0, 1)

    # (c) naive strain profile
    g_lo = naive["strain_ratio_lower"]
    g_naive = np.where(yy < yi, g_lo, 0.0)
    ax_c.plot(g_naive, yy, color="k", lw=1.1)

    # (d) observed profile of system A with its fits
    prof = ctx.tables.profiles[system]
    fit = ctx.system(system)
    y_frac = prof.get("y") / fit.Ly
    g = prof.get("shear_rate_ratio")
    ok = np.isfinite(g) & np.isfinite(y_frac)
    ax_d.plot(g[ok & fit.used], y_frac[ok & fit.used], "o", color=COLOR[system],
              markersize=2.6, markeredgewidth=0.6, zorder=3)
    ax_d.plot(g[ok & ~fit.used], y_frac[ok & ~fit.used], "o", color=COLOR[system],
              markerfacecolor="white", markersize=2.6, markeredgewidth=0.6, zorder=3)
    for shape, ys, gs in fit.fit_lines():
        ax_d.plot(gs, ys / fit.Ly, color=COLOR[system], **FIT_STYLE[shape])
    ax_d.plot(g_naive, yy, color="0.6", lw=0.8, ls="--", zorder=1)
    gmax = max(g_lo, float(np.nanmax(g[ok])) if ok.any() else 0.0)
    for ax in (ax_c, ax_d):
        ax.set_xlim(-0.25, 1.15 * gmax)
        ax.set_xlabel(r"$\gamma(y)/\gamma_\mathrm{glob}$")
    for ax, lab in ((ax_b, "(b)"), (ax_c, "(c)"), (ax_d, "(d)")):
        _interface_h(ax, yi)
        ax.tick_params(labelsize=6.5)
        ax.xaxis.label.set_size(8)
        ax.yaxis.label.set_size(8)
        panel_label(ax, lab, x=0.05, y=0.985, fontsize=8,
                    bbox=dict(boxstyle="round,pad=0.1", fc="white", ec="none"))
    ax_b.set_yticks([0, yi, 1])
    ax_b.set_yticklabels(["0", f"{yi:g}", "1"])
    ax_c.text(0.55 * gmax, 0.5 * (1 + yi), "rigid", ha="center", va="center",
              fontsize=7, color="0.3")
    return save(fig, out_dir, NAME)
