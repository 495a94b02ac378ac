#pragma once
// The contact rows of one step packed eight to a block for a vectorised
// Gauss–Seidel sweep.
//
// A block holds up to kBlockLanes consecutive rows of the sweep order (one
// strip) that touch pairwise distinct grains. Updating the rows of such a
// block one after the other or all at once gives the same numbers, because
// no row reads a velocity that another row of the block writes. Sweeping the
// blocks forward (backward) therefore is the scalar sweep over the same row
// order forward (backward), with the eight local solves done in the lanes
// of one AVX-512 register (or of two AVX2 registers, one after the other):
// the same iteration, up to the rounding of fused multiply-adds and of the
// order in which the sums are added. The block layout is the same for every
// instruction set, so that the blocks, like the sweep order, depend on the
// rows alone.
//
// The block stores each field as eight lanes (structure of arrays inside the
// block), so a field is one vector load; the grains' velocities and spins
// are gathered from and scattered back to their motion entries
// (grain_motion.hpp).
#include "granular/contact_law.hpp"
#include "granular/contact_residual.hpp"
#include "granular/grain_motion.hpp"
#include "granular/grains.hpp"
#include "granular/sweep_schedule.hpp"
#include "granular/thread_share.hpp"
#include "granular/vec3.hpp"

#include <cstdint>
#include <vector>

namespace granular {

struct ContactRow;

// Rows per block: one AVX-512 register of doubles. It may not exceed
// kSweepWindow, or blocks would break wherever a grain recurs.
inline constexpr int kBlockLanes = 8;
static_assert(kBlockLanes <= kSweepWindow);

// What one sweep over some rows adds up (see ContactSolver::solve).
struct SweepSums {
    double d_syy = 0.0, d_sxy = 0.0;  // change of sum b_y R_y, sum b_y R_x
    double abs_change = 0.0, abs_impulse = 0.0;
    double max_violation = 0.0;  // excess overlap after the step, before each update
    double change_norm2 = 0.0;   // sum |dR|^2 (conjugate gradient)
    void add(const SweepSums& o);
};

// 1/m, radius and R/I of a grain: what a row needs of its two grains.
struct GrainLever {
    double inv_mass, radius, spin_gain;
};

// What a sweep needs besides the rows.
struct SweepInputs {
    double beta = 0.0;           // conjugate-gradient step on the direction
    double dilation_rate = 0.0;  // dLy/dt / Ly
    double dt = 0.0;
    double penetration_tolerance = 0.0;
};

class RowBlocks {
public:
    // True when this build has the vector kernel (AVX-512, or AVX2 and FMA).
    static bool available();
    // The instruction set the engine's arithmetic was compiled for: the
    // vector kernel ("avx512", "avx2", "none") and whether multiply-adds are
    // fused ("+fma"). Two builds with different values give different last
    // bits, so a checkpoint of one does not continue bit for bit on the other.
    static const char* instruction_set();

    // Blocks from the rows in sweep order and their strips; the per-row
    // constants of the step are copied in, the impulses are not. `threads`
    // build strips (and then blocks) side by side: the blocks are the same
    // for any count.
    void build(const std::vector<ContactRow>& rows, const std::vector<GrainLever>& lever,
               const SweepSchedule& schedule, int threads = 1);
    // The rows' impulses into the blocks and back, on `threads` threads.
    void load_impulses(const std::vector<ContactRow>& rows, int threads = 1);
    void store_impulses(std::vector<ContactRow>& rows, int threads = 1) const;
    // Conjugate gradient: direction and last change to zero.
    void reset_directions(int threads = 1);

    // One sweep over the blocks of a strip, forward or backward.
    SweepSums sweep(int strip, bool forward, bool conjugate, bool track_overlap,
                    const SweepInputs& in, GrainMotion* motion);

    // The velocity-space residual (contact_residual.hpp) of a strip's rows
    // at the blocks' impulses and the given velocities (the same law as the
    // sweep, measured, nothing written).
    ContactResidual residual(int strip, double dilation_rate, const GrainMotion* motion) const;

    int blocks() const { return static_cast<int>(block_lanes_.size()); }
    // Block b holds the rows first_row(b) ... first_row(b) + lanes(b) - 1 of
    // the sweep order; the blocks of strip s are strip_begin(s) ... strip_begin(s + 1) - 1.
    int first_row(int b) const { return block_first_row_[b]; }
    int lanes(int b) const { return block_lanes_[b]; }
    int strip_begin(int s) const { return strip_block_begin_[s]; }
    // Rows in blocks of fewer than kBlockLanes rows (a grain recurred).
    int rows_in_partial_blocks() const { return partial_rows_; }

    // What every sweep reads of a block. The grains' 1/m and R/I come with
    // their velocities (grain_motion.hpp); the gap, which only the overlap
    // bound reads, is kept apart. Each field is one 64-byte line per block
    // that every sweep streams through the cache.
    struct alignas(64) Block {
        double nx[kBlockLanes], ny[kBlockLanes], nz[kBlockLanes];
        double rx[kBlockLanes], ry[kBlockLanes], rz[kBlockLanes];  // impulse
        double branch_y[kBlockLanes], image_vx[kBlockLanes];
        double inv_a_normal[kBlockLanes], inv_a_tangential[kBlockLanes];
        double friction[kBlockLanes], gap_rate[kBlockLanes];
        double radius_i[kBlockLanes], radius_j[kBlockLanes];
        int32_t i[kBlockLanes], j[kBlockLanes];
    };
    struct alignas(64) BlockGap {
        double gap[kBlockLanes];  // before the step (overlap bound only)
    };
    struct alignas(64) BlockDirection {
        double dx[kBlockLanes], dy[kBlockLanes], dz[kBlockLanes];  // direction
        double cx[kBlockLanes], cy[kBlockLanes], cz[kBlockLanes];  // last change
    };

private:
    template <bool kConjugate, bool kTrackOverlap>
    SweepSums sweep_blocks(int first, int stop, int step, const SweepInputs& in, GrainMotion* motion);

    std::vector<Block> blocks_;
    std::vector<BlockGap> gaps_;
    std::vector<BlockDirection> directions_;
    std::vector<int> block_lanes_;         // rows in each block (1..kBlockLanes)
    std::vector<int> block_first_row_;     // the block's first row in sweep order
    std::vector<int> strip_block_begin_;   // blocks of strip s: [begin[s], begin[s+1])
    std::vector<OwnLine<std::vector<int>>> strip_lanes_;  // build: rows per block, strip by strip
    int partial_rows_ = 0;
};

}  // namespace granular
