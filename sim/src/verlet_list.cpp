#include "granular/verlet_list.hpp"

#include <algorithm>
#include <cmath>

namespace granular {

bool VerletList::valid_for(double margin, double r_max) const {
    if (cutoff_ < 0.0 || margin > cutoff_) return false;
    const double reach = 2.0 * r_max + cutoff_;
    const double approach =
        2.0 * max_drift_ + (strain_ + std::abs(Ly_now_ / Ly_built_ - 1.0)) * reach;
    return approach < cutoff_ - margin;
}

const std::vector<CandidatePair>& VerletList::candidates(const ShearedCell& cell,
                                                         const Grains& grains, double margin,
                                                         double cutoff, double r_max) {
    Ly_now_ = cell.Ly;
    if (drift_.size() == grains.size() && valid_for(margin, r_max)) return pairs_;
    cutoff = std::max(cutoff, margin);
    search_.find_pairs(cell, grains.position, grains.radius, 2.0 * r_max + cutoff, cutoff,
                       pairs_);
    drift_.assign(grains.size(), Vec3::Zero());
    max_drift_ = 0.0;
    strain_ = 0.0;
    Ly_built_ = Ly_now_ = cell.Ly;
    cutoff_ = cutoff;
    ++rebuilds_;
    return pairs_;
}

void VerletList::advance(const ShearedCell& cell_before, const Grains& grains, double dt,
                         double Ly_after, int threads) {
    if (cutoff_ < 0.0 || drift_.size() != grains.size()) return;
    // The velocities are those the positions moved with (after wrapping, a
    // grain's v_x and y have changed together, so its drift has not). The
    // y used for the flow is the new one: the pair's b_y in the strain term
    // is then the new one as well, and any b_y of a pair that can come
    // within the margin is below the reach.
    const double G = cell_before.v_shear / cell_before.Ly;
    const double y_mid = 0.5 * Ly_after;
    const int n = static_cast<int>(grains.size());
    double largest = max_drift_;
#pragma omp parallel for num_threads(threads) schedule(static) reduction(max : largest) if (threads > 1)
    for (int i = 0; i < n; ++i) {
        Vec3 d = grains.velocity[i];
        d.x() -= G * (grains.position[i].y() - y_mid);
        drift_[i] += dt * d;
        largest = std::max(largest, drift_[i].norm());
    }
    max_drift_ = largest;
    strain_ += std::abs(G) * dt;
    Ly_now_ = Ly_after;
}

}  // namespace granular
