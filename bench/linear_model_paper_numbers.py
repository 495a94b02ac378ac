"""What the linear nonlocal model makes of the paper's own numbers
(pipeline/models/NONLOCAL_MODEL.md section 8).

    /usr/bin/python3 bench/linear_model_paper_numbers.py [--samples 400] [--Ly 32.7] [--mu-crit-err 0.002]

The paper quotes mu_crit of the three frictions and one mu_eff (with its
error) for the systems A, B and C, read here from
pipeline/values/paper_numbers.toml.  It gives no error for mu_crit and no box
height: both are assumptions of this script (--mu-crit-err; --Ly, the default
a cube of 5000 grains at Phi ~ 0.6).  The mu_eff predicted for B and C from a
calibration on A depend only on ell/Ly, so --Ly does not change them.
Prints a Markdown table: the model's window for mu_eff, the calibrated ell,
and the predictions of either calibration.
"""
import argparse
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
import numpy as np  # noqa: E402

from pipeline.analysis.measured import measured  # noqa: E402
from pipeline.analysis.records import Material, Profile, System  # noqa: E402
from pipeline.models import nonlocal_model  # noqa: E402
from pipeline.values.paper_comparison import load_paper_numbers  # noqa: E402

# (friction below, friction above, interface height / Ly) of the paper's systems
GEOMETRY = {"A": (0.1, 0.2, 0.5), "B": (0.1, 0.2, 0.7), "C": (0.1, 0.5, 0.5)}


def paper_inputs(numbers, Ly, mu_crit_err):
    """The systems' records from the paper's quoted numbers (no profiles, no fits)."""
    frictions = sorted({f for f_lo, f_up, _ in GEOMETRY.values() for f in (f_lo, f_up)})
    materials = {f: Material({"friction": f, "mu_crit": {"mean": numbers[f"mu_crit_{f:g}"]["value"],
                                                          "err": mu_crit_err}}) for f in frictions}
    none = np.zeros(0)
    no_profile = Profile(none, none, none, none, none, none)
    return {name: System(name, f_lo, f_up, frac, inertia=np.nan, Lx=Ly, Ly=Ly, Lz=Ly,
                         transient=0.0, strain=0.0,
                         mu_eff=measured(numbers[f"mu_eff_{name}"]["value"],
                                         numbers[f"mu_eff_{name}"]["err"]),
                         phi=measured(np.nan), lower=materials[f_lo], upper=materials[f_up],
                         profile=no_profile)
            for name, (f_lo, f_up, frac) in GEOMETRY.items()}


def cell(rec, digits=4):
    if rec is None or rec.get("mean") is None:
        return "–"
    err = rec.get("err")
    return f"{rec['mean']:.{digits}g} ± {err:.2g}" if err is not None else f"{rec['mean']:.{digits}g}"


def table(out, Ly):
    cal = out["calibrations"]
    rows = ["| | calibrated on A | calibrated on A, B, C |", "|---|---|---|"]
    ell = [{k: v / Ly if v is not None else None for k, v in cal[c]["ell"].items()} for c in ("A", "all")]
    rows.append(f"| ℓ/Ly | {cell(ell[0], 3)} | {cell(ell[1], 3)} (χ² = {cal['all']['chi2']:.2g}, "
                f"{cal['all']['dof']} dof) |")
    rows.append(f"| ℓ/d | {cell(cal['A']['ell_over_d'], 3)} | {cell(cal['all']['ell_over_d'], 3)} |")
    for name, s in out["systems"].items():
        window = s["mu_eff_window"]
        rows.append(f"| window of μ_eff({name}) | ({window['lower']:.4g}, {window['upper']:.4g}) | |")
    for q, label in (("mu_eff", "μ_eff"), ("A_lo_over_A_up", "A_lo/A_up"), ("k_lo", "k_lo·Ly")):
        for name, s in out["systems"].items():
            pair = [dict(s[key][q]) for key in ("prediction_calib_A", "prediction_calib_all")]
            if q == "k_lo":
                pair = [{k: v * Ly if v is not None else None for k, v in p.items()} for p in pair]
            rows.append(f"| {label}({name}) predicted | {cell(pair[0])} | {cell(pair[1])} |")
    return "\n".join(rows) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--samples", type=int, default=nonlocal_model.DEFAULT_SAMPLES)
    ap.add_argument("--Ly", type=float, default=32.7, help="box height in grain radii (assumed)")
    ap.add_argument("--mu-crit-err", type=float, default=0.002, help="error of every mu_crit (assumed)")
    args = ap.parse_args(argv)
    systems = paper_inputs(load_paper_numbers(), args.Ly, args.mu_crit_err)
    print(table(nonlocal_model.predict(systems, n_samples=args.samples), args.Ly), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
