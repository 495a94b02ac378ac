"""Figures of the reproduction of T. Unger, *Collective rheology in quasi
static shear flow of granular media*.

``/usr/bin/python3 -m figures --results R --profile P --out figures/out/P``
reads ``R/P/tables/`` and ``R/P/values.json`` (written by
``python3 -m pipeline values``) and draws ``figNN_<name>.{pdf,png}``: the
paper's eleven figures, fig12 (the linear nonlocal model) and fig13 (linear and
fluidity model against the profiles).  One module per
figure, each with ``NAME`` and ``plot(ctx, out_dir)``; no figure computes a
number.
"""

FIGURES = (
    "fig01_shear_cell",
    "fig02_solid_fraction_vs_inertia",
    "fig03_effective_friction_vs_inertia",
    "fig04_normal_stress_vs_inertia",
    "fig05_solid_fraction_vs_friction",
    "fig06_effective_friction_vs_friction",
    "fig07_normal_stress_vs_friction",
    "fig08_schematic_profiles",
    "fig09_shear_profile_AC",
    "fig10_shear_profile_AB",
    "fig11_solid_fraction_profile",
    "fig12_model_vs_simulation",
    "fig13_fluidity_model",
)
