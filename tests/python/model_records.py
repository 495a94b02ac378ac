"""Synthetic two-material systems as the models take them: the records of
pipeline/analysis/records.py (``System`` with its ``Material``s and
``Profile``) and the profile fits of pipeline/analysis/profile_fits.py
(``SystemFit``), for the tests of nonlocal_model.predict and
fluidity_model.predict."""
import math

import numpy as np

from pipeline.analysis.measured import measured
from pipeline.analysis.profile_fits import RegionFit, SystemFit
from pipeline.analysis.records import Material, Profile, System

NO_VALUE = (math.nan, math.nan)


def material(friction, mu_crit, err, slope=(1.0, 0.05), fit_inertia=()):
    """A critical.json entry as a record: μ_crit ± err, slope_mu and the fitted I."""
    return Material({"friction": friction, "dispersity": "mono",
                     "mu_crit": {"mean": mu_crit, "err": err},
                     "slope_mu": {"mean": slope[0], "err": slope[1]},
                     "fit_inertia": list(fit_inertia)})


def profile(y=(), rate=(), y_frac=None, Ly=1.0):
    """A layer profile of γ̇/γ̇_glob (Φ and the block errors unknown)."""
    y, rate = np.asarray(y, float), np.asarray(rate, float)
    unknown = np.full(y.size, np.nan)
    return Profile(y=y, y_frac=y / Ly if y_frac is None else np.asarray(y_frac, float),
                   shear_rate_ratio=rate, shear_rate_ratio_err=unknown, phi=unknown,
                   phi_err=unknown)


def system(name, lower, upper, interface, Ly, mu_eff, inertia=5e-4, layers=None):
    """A System record: two materials, the interface at y_int/Ly, μ_eff = (mean, err)."""
    return System(name=name, friction_lower=lower.friction, friction_upper=upper.friction,
                  interface=interface, inertia=inertia, Lx=Ly, Ly=Ly, Lz=Ly, transient=0.0,
                  strain=1.0, mu_eff=measured(*mu_eff), phi=measured(0.6, 1e-3), lower=lower,
                  upper=upper, profile=layers if layers is not None else profile(Ly=Ly))


def fit(system_record, k_lo=NO_VALUE, k_up=NO_VALUE, ratio=NO_VALUE, skip_layers=1):
    """A SystemFit whose fitted k are (mean, err) and whose amplitudes give
    A_lo/A_up = ratio (A_up = 1 exactly)."""
    Ly, frac = system_record.Ly, system_record.interface
    lo = RegionFit(0.5 * frac * Ly, 0.5 * frac * Ly, A=ratio[0], A_err=ratio[1],
                   k=k_lo[0], k_err=k_lo[1])
    up = RegionFit(0.5 * (1 + frac) * Ly, 0.5 * (1 - frac) * Ly, A=1.0, A_err=0.0,
                   k=k_up[0], k_err=k_up[1])
    n = system_record.profile.y.size
    return SystemFit(lo=lo, up=up, Ly=Ly, interface=frac, skip_layers=skip_layers,
                     used=np.ones(n, bool), lower=system_record.profile.y_frac < frac,
                     rho=np.zeros(2))
