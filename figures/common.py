"""Shared plumbing of the figure scripts: reading the analysis tables,
one matplotlib style, saving every figure as PDF and PNG, and small plotting
helpers that tolerate missing or NaN values.
"""
from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

STYLE_FILE = Path(__file__).with_name("style.mplstyle")
VALUE_COLUMNS = ("phi", "mu_eff", "sxx_syy", "szz_syy", "syy")
SYSTEMS = ("A", "B", "C")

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


class TableError(Exception):
    """A required table, file or column is missing or unreadable."""


# --------------------------------------------------------------------------
# tables
# --------------------------------------------------------------------------
class Table:
    """Columns of one CSV file: numeric columns as float arrays, others as
    arrays of str.  Missing columns raise TableError naming the file."""

    def __init__(self, columns: dict, name: str = "table"):
        self.columns = columns
        self.name = name
        lengths = {len(v) for v in columns.values()}
        self.n = lengths.pop() if lengths else 0

    def __len__(self):
        return self.n

    def __contains__(self, key):
        return key in self.columns

    def __getitem__(self, key):
        try:
            return self.columns[key]
        except KeyError:
            raise TableError(f"{self.name}: missing column '{key}'") from None

    def get(self, key, default=np.nan):
        """Float column, or a column filled with ``default`` if absent."""
        if key in self.columns:
            col = self.columns[key]
            if col.dtype.kind in "fiu":
                return col.astype(float)
        return np.full(self.n, default, dtype=float)

    def err(self, key):
        """Error column ``<key>_err`` (NaN where unknown)."""
        return self.get(key + "_err")

    def where(self, mask):
        mask = np.asarray(mask, bool)
        return Table({k: v[mask] for k, v in self.columns.items()}, self.name)

    def sorted_by(self, key):
        order = np.argsort(self.get(key), kind="stable")
        return Table({k: v[order] for k, v in self.columns.items()}, self.name)

    def require(self, *keys):
        for k in keys:
            self[k]
        return self


def read_csv(path: Path, name: str | None = None) -> Table:
    path = Path(path)
    name = name or path.name
    try:
        with path.open(newline="") as fh:
            reader = csv.reader(fh)
            header = next(reader, None)
            rows = [r for r in reader if r]
    except OSError as exc:
        raise TableError(f"cannot read {path}: {exc.strerror}") from None
    if header is None:
        raise TableError(f"{path}: empty file (no header)")
    header = [h.strip() for h in header]
    raw = {h: [] for h in header}
    for r in rows:
        for h, v in zip(header, r + [""] * (len(header) - len(r))):
            raw[h].append(v.strip())
    columns = {}
    for h, vals in raw.items():
        try:
            columns[h] = np.array([float(v) if v not in ("", "nan", "NaN", "None")
                                   else np.nan for v in vals], dtype=float)
        except ValueError:
            columns[h] = np.array(vals, dtype=str)
    return Table(columns, name)


def read_json(path: Path) -> dict:
    path = Path(path)
    try:
        return json.loads(path.read_text())
    except OSError as exc:
        raise TableError(f"cannot read {path}: {exc.strerror}") from None
    except json.JSONDecodeError as exc:
        raise TableError(f"{path}: invalid JSON ({exc.msg}, line {exc.lineno})") from None


# file name -> required columns
REQUIRED = {
    "inertia.csv": ("kind", "inertia", "phi", "mu_eff", "sxx_syy", "szz_syy"),
    "friction.csv": ("dispersity", "friction", "inertia", "phi", "mu_eff",
                     "sxx_syy", "szz_syy"),
    "critical_runs.csv": ("friction", "inertia", "phi", "mu_eff"),
    "systems.csv": ("system", "friction", "friction_upper", "interface", "Ly",
                    "mu_eff"),
    "profile_A.csv": ("y", "shear_rate_ratio", "phi"),
    "profile_B.csv": ("y", "shear_rate_ratio", "phi"),
    "profile_C.csv": ("y", "shear_rate_ratio", "phi"),
    "snapshot.csv": ("x", "y", "z", "radius"),
    "contacts.csv": ("i", "j", "kx", "ky", "kz", "fn"),
}
JSON_FILES = ("critical.json", "snapshot.json")


@dataclass
class Tables:
    """Everything the figures read from ``<results>/<profile>/tables``."""
    root: Path
    profile: str
    inertia: Table
    friction: Table
    critical_runs: Table
    systems: Table
    profiles: dict
    snapshot: Table
    snapshot_meta: dict
    contacts: Table  # force-carrying contacts of the snapshot's frame
    critical: dict

    @property
    def directory(self) -> Path:
        return self.root / self.profile / "tables"

    def system(self, name: str) -> dict:
        """Row of systems.csv for one system as a dict of floats."""
        sysnames = np.array([str(s).strip() for s in self.systems["system"]])
        hit = np.nonzero(sysnames == name)[0]
        if hit.size == 0:
            raise TableError(f"systems.csv: no row for system '{name}'")
        i = hit[0]
        out = {}
        for k, col in self.systems.columns.items():
            out[k] = col[i].item() if col.dtype.kind in "fiu" else str(col[i])
        return out


def load_tables(results, profile) -> Tables:
    directory = Path(results) / profile / "tables"
    if not directory.is_dir():
        raise TableError(f"missing tables directory {directory}")
    for fname in list(REQUIRED) + list(JSON_FILES):
        if not (directory / fname).is_file():
            raise TableError(f"missing table {directory / fname}")
    t = {f: read_csv(directory / f).require(*cols) for f, cols in REQUIRED.items()}
    critical = read_json(directory / "critical.json")
    if "materials" not in critical or "inertia_sweep" not in critical:
        raise TableError(f"{directory / 'critical.json'}: needs 'materials' and 'inertia_sweep'")
    snapshot_meta = read_json(directory / "snapshot.json")
    if "final_box" not in snapshot_meta:
        raise TableError(f"{directory / 'snapshot.json'}: missing 'final_box'")
    tables = Tables(root=Path(results), profile=profile,
                    inertia=t["inertia.csv"], friction=t["friction.csv"],
                    critical_runs=t["critical_runs.csv"],
                    systems=t["systems.csv"],
                    profiles={s: t[f"profile_{s}.csv"] for s in SYSTEMS},
                    snapshot=t["snapshot.csv"], snapshot_meta=snapshot_meta,
                    contacts=t["contacts.csv"],
                    critical=critical)
    for s in SYSTEMS:
        tables.system(s)  # every system must have its row
    return tables


# --------------------------------------------------------------------------
# numbers
# --------------------------------------------------------------------------
def finite(x) -> bool:
    try:
        return x is not None and math.isfinite(float(x))
    except (TypeError, ValueError):
        return False


def mean_err(d) -> tuple[float, float]:
    """(mean, err) of a {"mean","err"} record, NaN for whatever is missing."""
    if isinstance(d, dict):
        m, e = d.get("mean"), d.get("err")
    elif finite(d):
        m, e = d, None
    else:
        m, e = None, None
    return (float(m) if finite(m) else math.nan,
            float(e) if finite(e) else math.nan)


def record(mean, err=math.nan) -> dict:
    return {"mean": float(mean) if finite(mean) else math.nan,
            "err": float(err) if finite(err) else math.nan}


def material(critical: dict, friction: float):
    """Entry of critical.json 'materials' for a contact friction (or None)."""
    best = None
    for key, entry in critical.get("materials", {}).items():
        mu = entry.get("friction", key) if isinstance(entry, dict) else key
        try:
            mu = float(mu)
        except (TypeError, ValueError):
            continue
        if abs(mu - float(friction)) < 1e-9 * max(1.0, abs(mu)) + 1e-12:
            best = entry
    return best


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


@dataclass
class Context:
    """What every figure script gets: the tables, the fits, the values that
    go into values.json and, if available, the model prediction."""
    tables: Tables
    fits: dict
    values: dict
    model: dict | None = None
    notes: list = field(default_factory=list)

    def model_profile(self, system):
        """The model's predicted γ̇(y)/γ̇_glob for one system, or None."""
        try:
            prof = self.model["systems"][system]["prediction"]["profile"]
            y = np.asarray(prof["y"], float)
            g = np.asarray(prof["shear_rate_ratio"], float)
        except (TypeError, KeyError, ValueError):
            return None
        if y.shape != g.shape or y.size < 2:
            return None
        return y, g
