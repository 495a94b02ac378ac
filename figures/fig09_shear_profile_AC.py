"""Fig. 9: normalised shear strain γ(y)/γ_glob (= γ̇(y)/γ̇_glob) of systems A
(circles) and C (squares) against y, the interface as a double vertical line.
Lines: the fitted law of each material, A cos(k (y − y_c)) (solid) or
A cosh(k (y − y_c)) (dotted), whichever shape its fit found (values.json),
y_c the middle of each region.  Filled symbols: layers used in the fits; open: layers next to an
interface, left out.  Error bars: the block errors widened by each
material's factor of the layer error model (values.json layer_errors); a
system whose steady state is not shown (values.json steadiness) says so in
its legend entry.  If the nonlocal model has produced a prediction it is
drawn dashed grey: the one-length linear nonlocal model of
pipeline/models/NONLOCAL_MODEL.md (ℓ² γ̇'' = (μ_crit(y) − τ) γ̇), with μ_crit of each
material from the homogeneous runs (critical.json) and ℓ calibrated on the
measured μ_eff of all systems (values.json "model", calibration "all"); the
legend says so.  The fluidity model is drawn in Fig. 13 only.

``plot_profiles`` is shared with Fig. 10.
"""
from __future__ import annotations

import numpy as np
from matplotlib.lines import Line2D

from .common import (COLOR, FIT_LABEL, FIT_STYLE, LABEL, Context, errorbar, fmt_mu,
                     interface_line, new_figure, save)

NAME = "fig09_shear_profile_AC"


def system_label(ctx: Context, s):
    row = ctx.tables.system(s)
    flag = ctx.system(s).steadiness_flag
    return (rf"{s}: $(\mu_\mathrm{{lo}},\mu_\mathrm{{up}})=({fmt_mu(row['friction'])},"
            rf"{fmt_mu(row['friction_upper'])})$" + (f"\n   ({flag})" if flag else ""))


def model_label(ctx: Context) -> str:
    """Legend label of the grey curve: which model, calibrated on what (from
    values.json["model"]["calibrations"]["all"], whose prediction is drawn)."""
    cal = (ctx.values.get("model") or {}).get("calibrations", {}).get("all") or {}
    used = cal.get("systems_used") or []
    who = ", ".join(used) if used else "the two-material systems"
    ell = (cal.get("ell_over_d") or {}).get("mean")
    if cal.get("ell_at_search_bound"):
        tag = r"$\ell$ at its search bound"
    elif ell is not None and finite_number(ell):
        tag = rf"$\ell={ell:.2g}\,d$"
    else:
        tag = r"$\ell$ n/a"
    return ("nonlocal model\n"
            r"($\mu_\mathrm{crit}$: homogeneous runs;" "\n"
            rf"$\ell$ fitted to $\mu_\mathrm{{eff}}$ of {who};" "\n"
            f"{tag})")


def finite_number(x) -> bool:
    return isinstance(x, (int, float)) and np.isfinite(x)


def plot_profiles(ctx: Context, systems, markers):
    fig = new_figure(height_ratio=0.9)
    ax = fig.add_subplot(111)
    handles = []
    ymax = 0.0
    interfaces = []
    model_drawn = False
    shapes = set()
    for s, marker in zip(systems, markers):
        prof = ctx.tables.profiles[s]
        fit = ctx.system(s)
        color = COLOR[s]
        y = prof.get("y")
        g = prof.get("shear_rate_ratio")
        err = fit.widened_err(prof.err("shear_rate_ratio"), "shear_rate_ratio")
        used = fit.used
        ms = 4.5 if marker == "o" else 4
        errorbar(ax, y[used], g[used], err[used], marker=marker, color=color,
                 markersize=ms, zorder=3)
        errorbar(ax, y[~used], g[~used], err[~used], marker=marker, color=color,
                 markerfacecolor="white", markersize=ms, zorder=3)
        for shape, yy, gg in fit.fit_lines():
            ax.plot(yy, gg, color=color, zorder=2, **FIT_STYLE[shape])
            shapes.add(shape)
        mp = ctx.model_profile(s)
        if mp is not None:
            ax.plot(mp[0], mp[1], ls="--", color=COLOR["model"], lw=1.0, zorder=1)
            model_drawn = True
        handles.append(Line2D([], [], marker=marker, color=color, markersize=ms,
                              linestyle="none", label=system_label(ctx, s)))
        finite = g[np.isfinite(g)]
        if finite.size:
            ymax = max(ymax, float(finite.max()))
        interfaces.append((s, fit.y_int))
        ax.set_xlim(0.0, max(ax.get_xlim()[1], fit.Ly))
    Ly = max(ctx.system(s).Ly for s in systems)
    ax.set_xlim(0.0, Ly)
    ax.set_ylim(0.0, ymax * 1.12 if ymax > 0 else 1.0)
    # one double line per distinct interface position, named if they differ
    distinct = []
    for s, yi in interfaces:
        for d in distinct:
            if abs(d[1] - yi) < 0.01 * Ly:
                d[0].append(s)
                break
        else:
            distinct.append(([s], yi))
    for names, yi in distinct:
        interface_line(ax, yi)
        if len(distinct) > 1:
            ax.text(yi, 0.03, ", ".join(names), transform=ax.get_xaxis_transform(),
                    ha="center", va="bottom", fontsize=7,
                    bbox=dict(boxstyle="round,pad=0.1", fc="white", ec="none"))
    handles += [Line2D([], [], color="0.3", label=FIT_LABEL[shape], **FIT_STYLE[shape])
                for shape in sorted(shapes)]
    if model_drawn:
        handles.append(Line2D([], [], color=COLOR["model"], ls="--", label=model_label(ctx)))
    ax.set_xlabel(LABEL["y"])
    ax.set_ylabel(LABEL["strain"])
    # above the axes: the profiles and model curves can fill the whole panel
    ax.legend(handles=handles, loc="lower center", bbox_to_anchor=(0.5, 1.0),
              ncol=2, fontsize=6.8, columnspacing=0.9, handlelength=1.8)
    return fig


def plot(ctx: Context, out_dir):
    fig = plot_profiles(ctx, ("A", "C"), ("o", "s"))
    return save(fig, out_dir, NAME)
