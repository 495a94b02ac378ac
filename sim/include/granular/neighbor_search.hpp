#pragma once
// Cell-list search for pairs whose surfaces are closer than a cutoff, across
// periodic x/z faces and across the Lees–Edwards boundary in y (where the
// neighbouring row of cells is displaced by the shear offset).
#include "granular/sheared_cell.hpp"
#include "granular/thread_share.hpp"

#include <cstdint>
#include <vector>

namespace granular {

struct CandidatePair {
    int32_t i, j;  // i < j
    ImageShift image;
};

class NeighborSearch {
public:
    // max_reach: largest centre distance that can matter (2 r_max + margin).
    // Throws ConfigError if the box is too small for unique nearest images.
    void find_pairs(const ShearedCell& cell, const std::vector<Vec3>& position,
                    const std::vector<double>& radius, double max_reach, double gap_cutoff,
                    std::vector<CandidatePair>& out);

    // Threads for the pair collection (the cell binning stays on one):
    // the list is the same for any count. Below `grains` per thread the
    // collection runs on one thread (a parallel region costs more than
    // the work).
    void set_threads(int threads) { threads_ = threads < 1 ? 1 : threads; }
    void set_min_grains_per_thread(int grains) { min_grains_per_thread_ = grains < 1 ? 1 : grains; }

private:
    // The sorted, unique pairs whose i lies in [first, last).
    void collect_pairs(const ShearedCell& cell, const std::vector<Vec3>& position,
                       const std::vector<double>& radius, double gap_cutoff, int first,
                       int last, std::vector<CandidatePair>& out) const;

    std::vector<int32_t> cell_start_, cell_grains_, grain_cell_;
    std::vector<OwnLine<std::vector<CandidatePair>>> chunk_pairs_;  // one per thread
    int n_[3] = {0, 0, 0};
    int threads_ = 1;
    int min_grains_per_thread_ = kMinGrainsPerThread;
};

}  // namespace granular
