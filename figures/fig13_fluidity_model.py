"""Figure 13 (beyond the paper): the linear model and the fluidity model against the simulations.

Panels (a)-(c): the measured layer profiles γ̇(y)/γ̇_glob of systems A, B, C
with the continuous predictions of both models, each with its free length
calibrated on system A's μ_eff alone (for B and C these are predictions).
Panel (d): μ_eff of each system -- simulation, the lever rule with μ_crit and
with the measured μ(I), linear model and fluidity model (calibrated on A),
and the fluidity model at the paper's I_glob.

Everything drawn comes from values.json ("model", "fluidity_model",
"model_comparison"); this script computes no number.
"""
from __future__ import annotations

import numpy as np
from matplotlib.lines import Line2D

from .common import COLOR, LABEL, Context, errorbar, finite, interface_line, mean_and_err, new_figure, save

NAME = "fig13_fluidity_model"
SYSTEMS = ("A", "B", "C")
LINEAR_STYLE = dict(ls="--", lw=1.0, color=COLOR["model"])
FLUIDITY_STYLE = dict(ls="-", lw=1.1, color="k")
# panel (d): (label, marker, horizontal offset within a system's slot)
MU_SOURCES = (("simulation", "o", -0.28), (r"lever rule, $\mu_\mathrm{crit}$", "D", -0.14),
              (r"lever rule, $\mu(I)$", "d", 0.0),
              ("linear model", "v", 0.14), ("fluidity model", "s", 0.28))


def _profile(block):
    prof = (block or {}).get("profile")
    if not prof or prof.get("y") is None:
        return None
    y = np.asarray([np.nan if v is None else v for v in prof["y"]], float)
    g = np.asarray([np.nan if v is None else v for v in prof["shear_rate_ratio"]], float)
    return y, g


def _profile_panel(ax, ctx: Context, s, letter):
    prof = ctx.tables.profiles[s]
    row = ctx.tables.system(s)
    errorbar(ax, prof.get("y"), prof.get("shear_rate_ratio"), prof.err("shear_rate_ratio"),
             marker="o", color=COLOR[s], markersize=3, zorder=3)
    lin = _profile(ctx.values["model"]["systems"][s].get("prediction_calib_A"))
    flu = _profile(ctx.values["fluidity_model"]["systems"][s].get("prediction_calib_A"))
    if lin is not None:
        ax.plot(*lin, zorder=2, **LINEAR_STYLE)
    if flu is not None:
        ax.plot(*flu, zorder=2, **FLUIDITY_STYLE)
    Ly = float(row["Ly"])
    ax.set_xlim(0.0, Ly)
    ax.set_ylim(bottom=0.0)
    interface_line(ax, float(row["interface"]) * Ly)
    cmp_models = ctx.values["model_comparison"]["systems"][s]["models"]
    chi = [cmp_models[k]["profile_chi2"] for k in ("linear_calib_A", "fluidity_calib_A")]
    n = cmp_models["fluidity_calib_A"]["profile_layers"]
    text = f"({letter}) {s}"
    if all(finite(c) for c in chi):
        text += f"\n$\\chi^2$: {chi[0]:.0f} / {chi[1]:.0f} ({n} layers)"
    ax.set_title(text.replace("\n", ", "), fontsize=7, loc="left")
    ax.set_xlabel(LABEL["y"])


def _mu_panel(ax, ctx: Context):
    cmp_sys = ctx.values["model_comparison"]["systems"]
    for i, s in enumerate(SYSTEMS):
        entry = cmp_sys[s]
        values = (entry["measured"]["mu_eff"], entry["lever_rule"]["mu_eff"],
                  entry["lever_rule_rate"]["mu_eff"],
                  entry["models"]["linear_calib_A"]["mu_eff"]["prediction"],
                  entry["models"]["fluidity_calib_A"]["mu_eff"]["prediction"])
        for (label, marker, dx), rec in zip(MU_SOURCES, values):
            m, e = mean_and_err(rec)
            if finite(m):
                ax.errorbar(i + dx, m, yerr=e if finite(e) else None, marker=marker, ms=3.5,
                            color=COLOR[s], mfc="white" if label == "simulation" else COLOR[s],
                            ls="none", elinewidth=0.6, capsize=1.2)
        paper = (ctx.values["fluidity_model"]["inertia_dependence"]["mu_eff"].get(s) or {}).get("paper")
        if finite(paper):
            ax.plot(i + 0.42, paper, marker="_", ms=7, mew=1.2, color="k", ls="none")
    ax.set_xticks(range(len(SYSTEMS)), SYSTEMS)
    ax.set_xlim(-0.5, len(SYSTEMS) - 0.5)
    ax.set_ylabel(LABEL["mu_eff"])
    ax.text(0.03, 0.96, "(d)", transform=ax.transAxes, ha="left", va="top", fontsize=7)


def plot(ctx: Context, out_dir):
    fig = new_figure(height_ratio=0.95, layout="constrained")
    gs = fig.add_gridspec(3, 2, height_ratios=[0.16, 1, 1])
    leg_ax = fig.add_subplot(gs[0, :])
    leg_ax.axis("off")
    axes = [fig.add_subplot(gs[1 + i // 2, i % 2]) for i in range(4)]
    for ax, s, letter in zip(axes[:3], SYSTEMS, "abc"):
        _profile_panel(ax, ctx, s, letter)
    for ax in axes[:3:2]:
        ax.set_ylabel(LABEL["strain"])
    _mu_panel(axes[3], ctx)
    handles = [Line2D([], [], label="linear model, $\\ell$ from A", **LINEAR_STYLE),
               Line2D([], [], label="fluidity model, $A$ from A", **FLUIDITY_STYLE)]
    handles += [Line2D([], [], ls="none", marker=mk, ms=3.5, color="0.3",
                       mfc="white" if label == "simulation" else "0.3", label=label)
                for label, mk, _ in MU_SOURCES]
    handles.append(Line2D([], [], ls="none", marker="_", ms=7, mew=1.2, color="k",
                          label="fluidity model at the paper's $I$"))
    leg_ax.legend(handles=handles, loc="center", ncol=3, fontsize=6.5, handletextpad=0.3,
                  columnspacing=0.9, borderaxespad=0, labelspacing=0.2)
    return save(fig, out_dir, NAME)
