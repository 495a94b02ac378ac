"""The write-up's tables of the systems' profile checks, from values.json:

    steadiness_table.tex    per system: local strain of each material, the drift
                            of its mean Φ and γ̇ between the window's halves in σ,
                            and the criterion's answer
    layer_errors_table.tex  per system and material: χ²/ν of Φ(y) and γ̇(y)
                            with the block errors, the widening factor, χ²/ν after

Both only typeset values.json (pipeline/values/profile_checks.py computes).
"""
from __future__ import annotations

from .texformat import NA, latex_escape, tabular, value_tex

MATERIALS = ("lower", "upper")


def drift_sigma(drift: dict) -> str:
    """Δ/σ of a drift record, n/a when it is absent."""
    return NA if "absent" in drift else value_tex(drift["z"], 2)


def steadiness_table(values: dict) -> str:
    head = ["system", "material", r"$\gamma_\mathrm{loc}$ mean", r"$\gamma_\mathrm{loc}$ least",
            r"$\Delta\Phi/\sigma$", r"$\Delta\dot\gamma/\sigma$", "criterion"]
    body = []
    for s, entry in values["systems"].items():
        steady = entry["steadiness"]
        for material in MATERIALS:
            m = steady[material]
            strong = material == steady["strong_material"]
            body.append(" & ".join([
                s if material == "lower" else "",
                material + (" (strong)" if strong else ""),
                value_tex(m["local_strain"]["mean"], 2), value_tex(m["local_strain"]["least"], 2),
                drift_sigma(m["drift_phi"]), drift_sigma(m["drift_shear_rate_ratio"]),
                latex_escape(steady["verdict"]) if strong else ""]) + r" \\")
    return tabular("@{}llccccp{0.33\\linewidth}@{}", head, body)


def layer_errors_table(values: dict) -> str:
    head = ["system", "material"] + [rf"{q}: {c}" for q in (r"$\Phi$", r"$\dot\gamma$")
                                     for c in (r"$\chi^2_\nu$", "$s$", r"$\chi^2_\nu$ after")]
    body = []
    for s, entry in values["systems"].items():
        for material in MATERIALS:
            models = entry["layer_errors"][material]
            cells = [value_tex(models[q][k], 3) for q in ("phi", "shear_rate_ratio")
                     for k in ("chi2red_block", "scale", "chi2red_after")]
            body.append(" & ".join([s if material == "lower" else "", material] + cells) + r" \\")
    return tabular("@{}ll" + "c" * 6 + "@{}", head, body)
