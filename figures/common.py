"""Shared plumbing of the figure scripts: what they read (the tables and
values.json), one matplotlib style, saving every figure as PDF and PNG, and
small plotting helpers that tolerate missing or NaN values.  The figures
compute no number: fits, findings and model come from values.json.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import matplotlib

from pipeline.analysis.measured import finite, mean_and_err  # noqa: F401  (used by the figures)
from pipeline.analysis.profile_fits import curve
from pipeline.analysis.tables import Tables

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

STYLE_FILE = Path(__file__).with_name("style.mplstyle")

# Axis labels in the paper's notation.
LABEL = {
    "inertia": r"$I$",
    "phi": r"$\Phi$",
    "mu_eff": r"$\mu_\mathrm{eff}$",
    "friction": r"contact friction $\mu$",
    "stress_ratio": r"$\sigma_{xx}/\sigma_{yy}$,  $\sigma_{zz}/\sigma_{yy}$",
    "sxx_syy": r"$\sigma_{xx}/\sigma_{yy}$",
    "szz_syy": r"$\sigma_{zz}/\sigma_{yy}$",
    "y": r"$y$",
    "strain": r"$\gamma(y)/\gamma_\mathrm{glob}$",
    "phi_y": r"$\Phi(y)$",
}

# One colour per data family, used consistently across figures.
COLOR = {"series": "C0", "random": "C3", "poly": "C0", "mono": "C3",
         "A": "C0", "B": "C2", "C": "C3", "xx": "C0", "zz": "C3",
         "model": "0.55", "guide": "0.35"}


def fmt_mu(x) -> str:
    return f"{float(x):g}"


# --------------------------------------------------------------------------
# plotting
# --------------------------------------------------------------------------
def use_style():
    plt.style.use(str(STYLE_FILE))


def new_figure(height_ratio=0.76, width=None, **kw):
    """Figure of journal-column width (from the style) and the given height/width."""
    use_style()
    w = width or plt.rcParams["figure.figsize"][0]
    return plt.figure(figsize=(w, w * height_ratio), **kw)


def clean_err(err, n=None):
    """Error bars: NaN and negative entries become 0 (= no bar)."""
    if err is None:
        return None
    e = np.asarray(err, float)
    if n is not None and e.shape == ():
        e = np.full(n, float(e))
    e = np.where(np.isfinite(e) & (e > 0), e, 0.0)
    return e if np.any(e > 0) else None


def errorbar(ax, x, y, yerr=None, xerr=None, open_marker=False, **kw):
    """ax.errorbar that skips non-finite points and ignores unknown errors."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    if ax.get_xscale() == "log":
        ok &= x > 0
    if ax.get_yscale() == "log":
        ok &= y > 0
    yerr = clean_err(yerr[ok] if yerr is not None and np.ndim(yerr) == 1 else yerr,
                     ok.sum())
    xerr = clean_err(xerr[ok] if xerr is not None and np.ndim(xerr) == 1 else xerr,
                     ok.sum())
    if ax.get_yscale() == "log" and yerr is not None:
        # a bar reaching below zero is drawn down to the axis edge
        lower = np.minimum(yerr, y[ok] * (1 - 1e-9))
        yerr = np.vstack([lower, yerr])
    color = kw.pop("color", None)
    if open_marker:
        kw.setdefault("markerfacecolor", "white")
    kw.setdefault("linestyle", "none")
    kw.setdefault("elinewidth", 0.6)
    if not ok.any():
        # keep a legend entry even when there is nothing to show
        return ax.plot([], [], marker=kw.get("marker", "o"), color=color,
                       linestyle=kw["linestyle"], label=kw.get("label"),
                       markerfacecolor=kw.get("markerfacecolor"))[0]
    return ax.errorbar(x[ok], y[ok], yerr=yerr, xerr=xerr, color=color, **kw)


def interface_line(ax, x, **kw):
    """The paper's double vertical line marking a material interface."""
    xlim = ax.get_xlim()
    span = abs(xlim[1] - xlim[0]) or 1.0
    gap = 0.0035 * span
    kw.setdefault("color", "0.25")
    kw.setdefault("linewidth", 0.7)
    for dx in (-gap, gap):
        ax.axvline(x + dx, **kw)
    ax.set_xlim(xlim)


def panel_label(ax, text, x=0.03, y=0.95, **kw):
    kw.setdefault("fontweight", "bold")
    ax.text(x, y, text, transform=ax.transAxes, va="top", ha="left", **kw)


def log_limits(values, pad=1.6):
    """Limits for a log axis from the positive finite values (or None)."""
    v = np.asarray(values, float)
    v = v[np.isfinite(v) & (v > 0)]
    if v.size == 0:
        return None
    lo, hi = v.min(), v.max()
    if hi <= lo:
        lo, hi = lo / 3, hi * 3
    return lo / pad, hi * pad


def _densify(P, per_segment=12):
    """Points along a polyline (display coords), so segments count too."""
    if len(P) < 2:
        return P
    t = np.linspace(0.0, 1.0, per_segment, endpoint=False)
    seg = P[:-1, None, :] + (P[1:, None, :] - P[:-1, None, :]) * t[None, :, None]
    return np.vstack([seg.reshape(-1, 2), P[-1:]])


def drawn_points(ax) -> np.ndarray:
    """Everything drawn in ``ax`` (lines, markers, error bars), sampled as
    points in axes-fraction coordinates."""
    out = []
    to_axes = ax.transAxes.inverted()
    for line in ax.get_lines():
        xy = np.asarray(line.get_xydata(), float)
        if xy.size == 0:
            continue
        disp = line.get_transform().transform(xy)
        disp = disp[np.all(np.isfinite(disp), axis=1)]
        if line.get_linestyle() not in ("None", "none", "", " "):
            disp = _densify(disp)
        out.append(disp)
    for coll in ax.collections:
        segs = getattr(coll, "get_segments", None)
        if segs is None:
            continue
        for seg in segs():
            seg = np.asarray(seg, float)
            if seg.size:
                disp = coll.get_transform().transform(seg)
                out.append(_densify(disp[np.all(np.isfinite(disp), axis=1)]))
    if not out:
        return np.zeros((0, 2))
    return to_axes.transform(np.vstack(out))


def _count_inside(points, rect):
    x0, y0, x1, y1 = rect
    p = points
    return int(np.sum((p[:, 0] > x0) & (p[:, 0] < x1) & (p[:, 1] > y0) & (p[:, 1] < y1)))


def _overlap(a, b):
    return not (a[2] <= b[0] or b[2] <= a[0] or a[3] <= b[1] or b[3] <= a[1])


def emptiest_inset(ax, candidates, label_margin=(0.12, 0.12)):
    """Of the inset rectangles [x0, y0, w, h] (axes fraction), the first one
    that covers the fewest drawn points, its tick labels' margin included."""
    ax.figure.canvas.draw()
    pts = drawn_points(ax)
    mx, my = label_margin
    scores = [_count_inside(pts, (x0 - mx, y0 - my, x0 + w, y0 + h))
              for x0, y0, w, h in candidates]
    return candidates[int(np.argmin(scores))]


LEGEND_LOCS = ("upper right", "lower right", "upper left", "lower left",
               "center right", "center left", "upper center", "lower center")


def legend_clear_of(ax, avoid=(), locs=LEGEND_LOCS, **kw):
    """Legend at the location covering the fewest drawn points and none of
    the ``avoid`` rectangles ([x0, y0, x1, y1] in axes fraction)."""
    fig = ax.figure
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    pts = drawn_points(ax)
    to_axes = ax.transAxes.inverted()
    best = None
    for i, loc in enumerate(locs):
        leg = ax.legend(loc=loc, **kw)
        bb = to_axes.transform(leg.get_window_extent(renderer).get_points())
        rect = (bb[0, 0], bb[0, 1], bb[1, 0], bb[1, 1])
        score = _count_inside(pts, rect) + 10_000 * sum(_overlap(rect, a) for a in avoid)
        if best is None or score < best[0]:
            best = (score, loc)
        leg.remove()
    return ax.legend(loc=best[1], **kw)


def save(fig, out_dir, name) -> list[Path]:
    """Write ``name.pdf`` and ``name.png``; reproducible (no time stamps)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for ext, meta in (("pdf", {"CreationDate": None, "Creator": "figures"}),
                      ("png", {"Software": "figures"})):
        p = out_dir / f"{name}.{ext}"
        fig.savefig(p, metadata=meta)
        paths.append(p)
    plt.close(fig)
    return paths


# line style of a fitted region by the shape its fit found
FIT_STYLE = {"cos": dict(ls="-", lw=1.0), "cosh": dict(ls=":", lw=1.3)}
FIT_LABEL = {"cos": r"$\cos$ fit", "cosh": r"$\cosh$ fit"}


@dataclass
class SystemView:
    """What the profile figures draw of one system, from values.json."""
    values: dict
    y_frac: np.ndarray

    @property
    def Ly(self):
        return self.values["Ly"]

    @property
    def y_int(self):
        return self.values["interface"] * self.values["Ly"]

    @property
    def used(self):
        return np.asarray(self.values["layers_used"], bool)

    @property
    def lower(self):
        return self.y_frac < self.values["interface"]

    def widened_err(self, err, quantity):
        """Layer errors after the layer error model (values.json layer_errors):
        each material's block errors times its widening factor s; the layers
        next to an interface, in no material's fit, keep their block errors."""
        err = np.array(err, float)
        for material, region in (("lower", self.lower), ("upper", ~self.lower)):
            scale = self.values["layer_errors"][material][quantity]["scale"]
            err[region & self.used] *= scale
        return err

    @property
    def steadiness_flag(self):
        """'' for a system shown steady, else a short note for its legend
        entry: 'drifting' or 'steady state not shown' (values.json steadiness)."""
        state = self.values["steadiness"]["state"]
        return {"steady": "", "drifting": "drifting"}.get(state, "steady state not shown")

    def fit_lines(self, n=200):
        """[(shape, y, g)] of the lower and upper fitted laws over their regions."""
        out = []
        for side in ("lo", "up"):
            v = self.values
            y_c, hw = v[f"y_c_{side}"], v[f"half_width_{side}"]
            y = np.linspace(y_c - hw, y_c + hw, n)
            out.append((v[f"shape_{side}"], y, curve(v[f"shape_{side}"], v[f"A_{side}"]["mean"],
                                                     v[f"k_{side}"]["mean"], y_c, y)))
        return out


@dataclass
class Context:
    """What every figure script gets: the tables and values.json."""
    tables: Tables
    values: dict
    notes: list = field(default_factory=list)

    def system(self, name) -> SystemView:
        return SystemView(self.values["systems"][name],
                          self.tables.profiles[name].get("y_frac"))

    def model_profile(self, system):
        """The model's predicted γ̇(y)/γ̇_glob for one system (None if the
        model could not predict it; values.json notes say why)."""
        prof = self.values["model"]["systems"][system]["prediction"]["profile"]
        if prof is None:
            return None
        return np.asarray(prof["y"], float), np.asarray(prof["shear_rate_ratio"], float)
