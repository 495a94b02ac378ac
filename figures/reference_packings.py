"""Literature values of the solid fraction of random packings of equal
spheres, drawn as reference lines in Fig. 5.  This module is the one place
these numbers are written: figures and tests import them from here.

PHI_RCP
    Random close packing, Φ ≈ 0.64: the densest random packing of equal
    spheres, reached by shaking or compressing them (G. D. Scott and
    D. M. Kilgour, J. Phys. D: Appl. Phys. 2, 863 (1969); J. D. Bernal and
    J. Mason, Nature 188, 910 (1960)).
PHI_RLP
    Random loose packing, Φ ≈ 0.55: the loosest mechanically stable random
    packing of equal frictional spheres, reached by sedimentation in the
    limit of vanishing effective gravity (G. Y. Onoda and E. G. Liniger,
    Phys. Rev. Lett. 64, 2727 (1990)).

Both are for monodisperse spheres; a polydisperse packing can be denser.
They are external constants, not results of this project.
"""

PHI_RCP = 0.64
PHI_RLP = 0.55

# short names and sources, for legends and captions
RCP_NAME, RCP_SOURCE = "random close packing", "Scott & Kilgour 1969"
RLP_NAME, RLP_SOURCE = "random loose packing", "Onoda & Liniger 1990"


def legend_label(kind: str) -> str:
    """'RCP, Φ = 0.64 (Scott & Kilgour 1969)' style label for 'RCP' or 'RLP'."""
    value, source = {"RCP": (PHI_RCP, RCP_SOURCE), "RLP": (PHI_RLP, RLP_SOURCE)}[kind]
    return rf"{kind} $\Phi={value:g}$ ({source})"
