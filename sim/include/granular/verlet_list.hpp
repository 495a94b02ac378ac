#pragma once
// Candidate pairs kept over several steps (a Verlet list with a skin).
//
// The list holds every pair whose gap was below `cutoff` when it was built.
// A pair left out had a gap of at least `cutoff`; since then its gap can
// have shrunk by at most
//     2 max_i |drift_i| + (strain + |Ly/Ly_built - 1|) * reach,
// where drift_i is grain i's displacement relative to the mean shear flow
// u_x = G (y - Ly/2), strain = sum G dt is the shear the flow has carried out
// (the flow moves two grains apart by G b_y per unit time, across the
// Lees–Edwards boundary too, where the image offset grows by G Ly per unit
// time), and the last term is the affine stretch of y. The list is valid for
// a step whose rows need gaps below `margin` while that bound stays below
// cutoff - margin; otherwise it is rebuilt.
#include "granular/grains.hpp"
#include "granular/neighbor_search.hpp"
#include "granular/sheared_cell.hpp"

#include <vector>

namespace granular {

class VerletList {
public:
    // The candidates for a step whose rows need gaps below `margin`,
    // rebuilt with gap cutoff `cutoff` (>= margin) if the kept list cannot
    // guarantee them. Pairs are sorted by (i, j); their image labels are
    // those of the build (the solver recomputes the nearest image).
    const std::vector<CandidatePair>& candidates(const ShearedCell& cell, const Grains& grains,
                                                 double margin, double cutoff, double r_max);

    // After the positions have moved by dt * velocity (and y by the box
    // stretch): accumulate the displacement the bound above needs, on
    // `threads` threads (each grain's sum and the largest drift are the same
    // for any count).
    void advance(const ShearedCell& cell_before, const Grains& grains, double dt,
                 double Ly_after, int threads = 1);

    // Threads for the neighbour search of a rebuild (same list for any count).
    void set_threads(int threads) { search_.set_threads(threads); }

    // Forget the list (e.g. after positions were set from outside).
    void invalidate() { cutoff_ = -1.0; }

    bool valid_for(double margin, double r_max) const;
    long long rebuilds() const { return rebuilds_; }
    double cutoff() const { return cutoff_; }

private:
    NeighborSearch search_;
    std::vector<CandidatePair> pairs_;
    std::vector<Vec3> drift_;  // displacement relative to the mean shear flow since the build
    double max_drift_ = 0.0;
    double strain_ = 0.0;      // sum G dt since the build
    double Ly_built_ = 0.0, Ly_now_ = 0.0;
    double cutoff_ = -1.0;     // < 0: no list
    long long rebuilds_ = 0;
};

}  // namespace granular
