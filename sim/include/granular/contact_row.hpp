#pragma once
// One contact of a step as the contact solve sees it, and the impulse it
// carries over to the next step (the warm start), with the order in which
// both are matched.
#include "granular/contact_law.hpp"
#include "granular/sheared_cell.hpp"
#include "granular/vec3.hpp"

#include <cstdint>

namespace granular {

// One contact of the step. The first 64 bytes are what every update reads
// and writes; per-grain data (masses, radii) is read from the grain arrays.
struct ContactRow {
    int32_t i, j;
    Vec3 normal;           // unit, from the image of j towards i
    Vec3 impulse;          // on i (minus on j), over the step
    double branch_y;       // y component of the branch vector (dilation term)
    double image_vx;       // k_y * v_shear: x velocity of j's image
    ContactLaw law;        // 1/a_n, 1/a_t, mu
    double gap_rate;       // gap target per dt (see overlap_correction)
    double gap;            // before the step (negative: overlap)
    ImageShift image;
};

struct WarmStartEntry {
    int32_t i, j;
    ImageShift image;
    Vec3 impulse;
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
