"""Figure 12 (beyond the paper): nonlocal-model predictions against the simulations.

Four panels -- mu_eff, k_lo, k_up and A_lo/A_up -- each plotting the value the
model predicts from homogeneous data (mu_crit of each material plus one length
ell) against the value measured in the two-material systems A, B, C.  Colour
marks the system, the marker the calibration of ell: on system A alone (open
circles; A's own mu_eff is then an input, not a prediction) or on all three
systems (filled squares).  The dashed line is perfect agreement.

values.json["model"] is what pipeline.models.nonlocal_model.predict returned.
"""
from __future__ import annotations

import math

from matplotlib.lines import Line2D

from .common import COLOR, Context, finite, mean_and_err, new_figure, save

NAME = "fig12_model_vs_simulation"
QUANTITIES = [  # key, panel title
    ("mu_eff", r"$\mu_\mathrm{eff}$"),
    ("k_lo", r"$k_\mathrm{lo}$  [1/$r$]"),
    ("k_up", r"$k_\mathrm{up}$  [1/$r$]"),
    ("A_lo_over_A_up", r"$A_\mathrm{lo}/A_\mathrm{up}$"),
]


def _val(entry):
    """(mean, err) of a record; an unknown error draws no bar (0)."""
    m, e = mean_and_err(entry)
    return m, e if finite(e) else 0.0


def _systems(model):
    systems = model.get("systems") if isinstance(model, dict) else None
    return systems if isinstance(systems, dict) else {}


def _calibration_keys(model):
    """[(prediction key, legend label, marker style)] for the single-system and global fits."""
    cals = model.get("calibrations", {}) if isinstance(model, dict) else {}
    cals = cals if isinstance(cals, dict) else {}
    out = []
    singles = [k for k in cals if k != "all"]
    for key in singles[:1]:
        ell = _val(cals[key].get("ell_over_d"))[0] if isinstance(cals[key], dict) else math.nan
        tag = f"$\\ell = {ell:.2g}\\,d$" if math.isfinite(ell) else r"$\ell$ n/a"
        out.append((f"prediction_calib_{key}", f"calibrated on {key} ({tag})",
                    dict(marker="o", mfc="white", ms=4.5, mew=1.0)))
    if isinstance(cals.get("all"), dict):
        used = cals["all"].get("systems_used") or []
        ell = _val(cals["all"].get("ell_over_d"))[0]
        tag = f"$\\ell = {ell:.2g}\\,d$" if math.isfinite(ell) else r"$\ell$ n/a"
        who = ", ".join(used) if used else "all"
        out.append(("prediction_calib_all", f"calibrated on {who} ({tag})",
                    dict(marker="s", ms=3.5, mew=0.8)))
    return out


def _limits(points, log):
    """Common x/y range covering the means and (capped) error bars."""
    lo, hi = math.inf, -math.inf
    for x, ex, y, ey in points:
        for m, e in ((x, ex), (y, ey)):
            if not math.isfinite(m):
                continue
            e = min(e, 0.5 * abs(m)) if log else min(e, abs(m) + 1e-12)
            lo, hi = min(lo, m - e), max(hi, m + e)
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return None
    if log:
        lo = max(lo, 1e-3 * hi)
        f = (hi / lo) ** 0.08
        return lo / f, hi * f
    pad = 0.08 * (hi - lo) if hi > lo else 0.05 * max(abs(hi), 1e-3)
    return lo - pad, hi + pad


def _dodge(lim, log, i, n):
    """Horizontal offset of calibration i of n (a small fraction of the axis span)."""
    if n < 2 or lim is None:
        return lambda x: x
    frac = 0.012 * (2 * i - (n - 1))
    if log:
        f = (lim[1] / lim[0]) ** frac
        return lambda x: x * f
    dx = frac * (lim[1] - lim[0])
    return lambda x: x + dx


def _collect(model, key, cal_keys):
    """[(system, calibration index, x, ex, y, ey)] with finite x and y."""
    systems = _systems(model)
    rows = []
    for name in sorted(systems):
        sysd = systems[name] if isinstance(systems[name], dict) else {}
        x, ex = _val((sysd.get("measured") or {}).get(key))
        for i, (pkey, _, _) in enumerate(cal_keys):
            y, ey = _val((sysd.get(pkey) or {}).get(key))
            rows.append((name, i, x, ex, y, ey))
    return rows


def _panel(ax, model, key, title, cal_keys, colours):
    rows = _collect(model, key, cal_keys)
    points = [r for r in rows if math.isfinite(r[2]) and math.isfinite(r[4])]
    ax.text(0.05, 0.95, title, transform=ax.transAxes, ha="left", va="top")
    if not points:
        # nothing to compare with: at least list the predictions of the last calibration
        preds = [f"{r[0]}: {r[4]:.3g}" for r in rows if r[1] == len(cal_keys) - 1 and math.isfinite(r[4])]
        msg = "no measured value" + ("\n\npredicted\n" + "\n".join(preds) if preds else "")
        ax.text(0.5, 0.42, msg, ha="center", va="center", transform=ax.transAxes, color="0.4",
                fontsize="small")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_box_aspect(1)
        return
    pos = [v for p in points for v in (p[2], p[4])]
    log = key == "A_lo_over_A_up" and min(pos) > 0 and max(pos) / min(pos) > 6
    lim = _limits([(p[2], p[3], p[4], p[5]) for p in points], log)
    if log:
        ax.set_xscale("log")
        ax.set_yscale("log")
    ax.plot(lim, lim, ls="--", lw=0.7, color="0.5", zorder=1)
    for name, i, x, ex, y, ey in points:
        kw = dict(cal_keys[i][2])
        kw["mfc"] = "white" if kw.get("mfc") == "white" else colours[name]
        shift = _dodge(lim, log, i, len(cal_keys))
        ax.errorbar(shift(x), y, xerr=ex, yerr=ey, ls="none", color=colours[name],
                    mec=colours[name], elinewidth=0.6, capsize=1.2, zorder=3 + i, **kw)
        if key == "mu_eff" and cal_keys[i][0] == f"prediction_calib_{name}":
            # the calibrating system's own mu_eff is an input: say so on the plot
            ax.annotate("input", (shift(x), y), xytext=(-3, -4), textcoords="offset points",
                        ha="right", va="top", fontsize=6, color="0.35")
    ax.set_xlim(lim)
    ax.set_ylim(lim)
    ax.set_aspect("equal", adjustable="box")
    if not log:
        ax.locator_params(axis="both", nbins=4)


def plot(ctx: Context, out_dir):
    model = ctx.values["model"]
    cal_keys = _calibration_keys(model)
    names = sorted(_systems(model))
    colours = {name: COLOR[name] for name in names}
    fig = new_figure(height_ratio=1.03, layout="constrained")
    gs = fig.add_gridspec(3, 2, height_ratios=[0.21, 1, 1])
    leg_ax = fig.add_subplot(gs[0, :])
    leg_ax.axis("off")
    axes = [fig.add_subplot(gs[1 + i // 2, i % 2]) for i in range(4)]
    for ax, (key, title) in zip(axes, QUANTITIES):
        _panel(ax, model, key, title, cal_keys, colours)
    for ax in axes[2:]:
        ax.set_xlabel("measured")
    for ax in axes[::2]:
        ax.set_ylabel("predicted")
    handles = [Line2D([], [], ls="none", marker="o", ms=4.5, color=colours[n], label=f"system {n}")
               for n in names]
    for _, label, style in cal_keys:
        kw = {k: v for k, v in style.items() if k != "mfc"}
        handles.append(Line2D([], [], ls="none", color="0.25", mec="0.25", label=label,
                              mfc="white" if style.get("mfc") == "white" else "0.25", **kw))
    # one legend: systems in the first column, calibrations in the second
    n_sys, n_cal = len(names), len(cal_keys)
    rows = max(n_sys, n_cal, 1)
    blank = Line2D([], [], ls="none", label=" ")
    col1 = handles[:n_sys] + [blank] * (rows - n_sys)
    col2 = handles[n_sys:] + [blank] * (rows - n_cal)
    leg_ax.legend(handles=col1 + col2, loc="center", ncol=2, handletextpad=0.2,
                  columnspacing=1.0, borderaxespad=0, labelspacing=0.2)
    return save(fig, out_dir, NAME)
