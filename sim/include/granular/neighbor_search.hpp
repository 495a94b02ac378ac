#pragma once
// Cell-list search for pairs whose surfaces are closer than a cutoff, across
// periodic x/z faces and across the Lees–Edwards boundary in y (where the
// neighbouring row of cells is displaced by the shear offset).
#include "granular/sheared_cell.hpp"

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

private:
    std::vector<int32_t> cell_start_, cell_grains_, grain_cell_;
    int n_[3] = {0, 0, 0};
};

}  // namespace granular
