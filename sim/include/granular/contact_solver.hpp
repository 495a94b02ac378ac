#pragma once
// Non-linear Gauss–Seidel over all contacts of one Moreau–Jean step, with the
// barostat's box velocity as one more unknown updated inside the sweep.
#include "granular/contact_law.hpp"
#include "granular/grains.hpp"
#include "granular/neighbor_search.hpp"
#include "granular/sheared_cell.hpp"

#include <cmath>
#include <cstdint>
#include <vector>

namespace granular {

// Contact friction as a property of the contact point's height
// (two-material cells): mu_lower in [0, interface*Ly), mu_upper above.
struct FrictionField {
    double mu_lower = 0.0;
    double mu_upper = 0.0;
    double interface_fraction = 1.0;  // 1: one material everywhere
    double at(double y, double Ly) const {
        double s = y / Ly;
        s -= std::floor(s);
        return s < interface_fraction ? mu_lower : mu_upper;
    }
};

// Everything the sweep needs about one contact, stored together for locality.
struct ContactRow {
    int32_t i, j;
    ImageShift image;
    Vec3 normal;   // unit, from the image of j towards i
    Vec3 impulse;  // on i (minus on j), over the step
    double branch_y;       // y component of the branch vector (dilation term)
    double image_vx;       // k_y * v_shear: x velocity of j's image
    double radius_i, radius_j;
    double inv_mass_i, inv_mass_j;
    double spin_gain_i, spin_gain_j;  // R / I: spin change per unit (n x impulse)
    double a_normal, a_tangential;
    ContactLaw law;
    double gap;       // before the step (negative: overlap)
    double gap_rate;  // gap target per dt (see overlap_correction)
};

struct SolveStats {
    int sweeps = 0;
    double residual = 0.0;  // last sweep's sum|dR| / sum|R|
    bool converged = false;
};

struct WarmStartEntry {
    int32_t i, j;
    ImageShift image;
    Vec3 impulse;
};

struct BarostatState {
    double mass = 1.0;             // M of the Ly degree of freedom
    double target_pressure = 1.0;  // sigma_yy imposed
    bool enabled = true;
};

class ContactSolver {
public:
    // Contact rows from candidate pairs; impulses warm-started from `previous`
    // (matched by pair and image; both lists sorted by (i, j, image)).
    void build(const ShearedCell& cell, const Grains& grains,
               const std::vector<CandidatePair>& pairs, const FrictionField& friction,
               double dt, double overlap_correction,
               const std::vector<WarmStartEntry>& previous);

    // Gauss–Seidel until sum|dR|/sum|R| < tolerance or max_sweeps. Updates
    // grain velocities/spins in place (they enter as free velocities) and
    // cell.Ly_rate (enters as the previous box velocity).
    SolveStats solve(ShearedCell& cell, Grains& grains, const BarostatState& barostat,
                     double dt, double tolerance, int max_sweeps);

    const std::vector<ContactRow>& rows() const { return rows_; }
    void export_warm_start(std::vector<WarmStartEntry>& out) const;

    int active_contacts() const;  // rows carrying a non-zero impulse
    double max_overlap() const;   // largest -gap (0 if none)

private:
    void sweep_range(int begin, int end, int step, ShearedCell& cell, Grains& grains,
                     double box_gain, double& sum_change, double& sum_impulse);
    std::vector<ContactRow> rows_;
};

// Lexicographic order used for warm-start matching.
inline bool contact_key_less(int32_t ai, int32_t aj, const ImageShift& ak, int32_t bi,
                             int32_t bj, const ImageShift& bk) {
    if (ai != bi) return ai < bi;
    if (aj != bj) return aj < bj;
    if (ak.ky != bk.ky) return ak.ky < bk.ky;
    if (ak.kx != bk.kx) return ak.kx < bk.kx;
    return ak.kz < bk.kz;
}

}  // namespace granular
