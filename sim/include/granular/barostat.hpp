#pragma once
// The Andersen-type barostat on Ly: the box height is one more degree of
// freedom, of mass M, driven by the imposed sigma_yy and by the contacts.
//
// Over a step the box velocity changes by dt (A sigma_kin - p A) / M from
// the grains' y fluctuations and the imposed stress (its free update), and
// by sum_c R_y b_y / (Ly M) from the contact impulses, which is the
// generalised force of a contact on Ly: its relative velocity contains
// (dLy/dt / Ly) b_y e_y.
#include "granular/grains.hpp"

#include <algorithm>
#include "granular/sheared_cell.hpp"

namespace granular {

struct BarostatState {
    double mass = 1.0;             // M of the Ly degree of freedom
    double target_pressure = 1.0;  // sigma_yy imposed
    bool enabled = true;
    // A bound on |dLy/dt| (0: none), used while the packing is prepared. It
    // holds inside the contact solve, wherever the box velocity changes, so
    // that the impulses are those of the box velocity the step then uses.
    double max_rate = 0.0;
};

// The box velocity the contacts see: `rate` within the bound.
inline double bounded_box_rate(double rate, const BarostatState& barostat) {
    const double cap = barostat.max_rate;
    return cap > 0.0 ? std::clamp(rate, -cap, cap) : rate;
}

// The free update of the box velocity over a step (in `cell`), before any
// contact acts; returns the gain of the contact impulses on it,
// d(Ly_rate) / d(sum R_y b_y) (0 with the barostat off: Ly_rate unchanged).
double box_free_update(ShearedCell& cell, const Grains& grains, const BarostatState& barostat,
                       double dt);

}  // namespace granular
