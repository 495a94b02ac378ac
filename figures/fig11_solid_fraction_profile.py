"""Fig. 11: local solid fraction Φ(y) of system A, the interface as a double
vertical line, and dashed horizontal lines at the critical solid fraction
Φ_crit of each material (homogeneous shear, I → 0; critical.json).  Open
symbols: layers next to an interface.  Error bars: the block errors widened
by each material's factor of the layer error model (values.json
layer_errors).  A Φ_crit from a critical series with a slope of the wrong
sign says so in its legend entry, and a system whose steady state is not
shown says so above the legend."""
from __future__ import annotations

import numpy as np

from .common import (COLOR, LABEL, Context, errorbar, fmt_mu, interface_line,
                     mean_and_err, new_figure, save)

NAME = "fig11_solid_fraction_profile"


def critical_flag(ctx: Context, friction) -> str:
    """' (wrong-sign slope)' when the critical series of this friction has a
    slope of the wrong sign (values.json materials wrong_sign_slopes)."""
    for entry in ctx.values["materials"].values():
        if abs(entry["friction"] - friction) < 1e-9 and entry["wrong_sign_slopes"]:
            return " (wrong-sign slope)"
    return ""


def plot(ctx: Context, out_dir, system="A"):
    prof = ctx.tables.profiles[system]
    fit = ctx.system(system)
    phi_profile = ctx.values[f"phi_profile_{system}"]
    row = ctx.tables.system(system)
    y, phi = prof.get("y"), prof.get("phi")
    err = fit.widened_err(prof.err("phi"), "phi")
    fig = new_figure(height_ratio=0.84)
    ax = fig.add_subplot(111)
    colors = {"lo": COLOR["poly"], "up": COLOR["mono"]}
    # the y range holds every point with its (widened) error bar: none is cut
    ok = np.isfinite(phi) & np.isfinite(err)
    vals = list(phi[ok] - err[ok]) + list(phi[ok] + err[ok])
    for side, region, mu, where in (("lo", fit.lower, row["friction"], "lower"),
                                    ("up", ~fit.lower, row["friction_upper"], "upper")):
        c = colors[side]
        m_used = region & fit.used
        m_skip = region & ~fit.used
        label = rf"{'lower' if side == 'lo' else 'upper'} material, $\mu={fmt_mu(mu)}$"
        errorbar(ax, y[m_used], phi[m_used], err[m_used], marker="o", color=c,
                 label=label, zorder=3)
        errorbar(ax, y[m_skip], phi[m_skip], err[m_skip], marker="o", color=c,
                 markerfacecolor="white", zorder=3)
        pc, pe = mean_and_err(phi_profile[where]["phi_crit"])
        wrong = critical_flag(ctx, mu)
        ax.axhline(pc, color=c, ls="--", lw=0.9, zorder=1,
                   label=rf"$\Phi_\mathrm{{crit}}(\mu={fmt_mu(mu)})$" + wrong)
        ax.axhspan(pc - pe, pc + pe, color=c, alpha=0.12, lw=0, zorder=0)
        vals.append(pc)
    ax.set_xlim(0.0, fit.Ly)
    if vals:
        lo, hi = min(vals), max(vals)
        pad = 0.12 * (hi - lo if hi > lo else 0.01)
        ax.set_ylim(lo - pad, hi + pad)
    interface_line(ax, fit.y_int)
    ax.set_xlabel(LABEL["y"])
    ax.set_ylabel(LABEL["phi_y"])
    flag = fit.steadiness_flag
    ax.legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=2, fontsize=7,
              columnspacing=1.0, title=f"system {system}: {flag}" if flag else None,
              title_fontsize=7)
    return save(fig, out_dir, NAME)
