#pragma once
// The accelerator of the sweeps: a non-smooth conjugate gradient
// (Fletcher–Reeves on the Gauss–Seidel map G).
//
// A sweep's corrections g = G(x) - x act as the negative gradient; the
// direction is p <- beta p + g with beta = |g|^2 / |g_prev|^2, restarted
// (beta = 0) when the corrections grew, and the impulses move by beta p
// before the next sweep. The grains, the box velocity and the stress sum are
// linear in the impulses, so their images of p follow the same recursion
// with g = their change over the last sweep. The rows' impulses and the
// grains are moved by the kernels and ContactSolver (they are many); this
// holds the recursion's scalars: beta, and the images in the box velocity
// and in sum b_y R_y. At a fixed point of G, g = 0 and the moves vanish: the
// solution is the Gauss–Seidel one.
#include "granular/row_blocks.hpp"

namespace granular {

class ConjugateMoves {
public:
    explicit ConjugateMoves(double box_rate) : box_start_(box_rate) {}

    // The step on the direction before sweep `sweep` (0 for the first two).
    double beta(int sweep) const {
        if (sweep < 2 || !(norm2_before_ > 0.0)) return 0.0;
        const double b = norm2_last_ / norm2_before_;
        return b > 1.0 ? 0.0 : b;
    }
    // Moves the box velocity by beta times its direction, and updates the
    // direction with the box's change over the last sweep.
    void move_box(double beta, double& box_rate) {
        const double move = beta * box_direction_;
        box_direction_ = move + (box_rate - box_start_);
        box_rate += move;
        box_start_ = box_rate;
    }
    // The move of the stress sum (the caller adds it), likewise.
    double move_stress(double beta) {
        const double move = beta * stress_direction_;
        stress_direction_ = move + stress_change_last_;
        return move;
    }
    void end_sweep(const SweepSums& total) {
        norm2_before_ = norm2_last_;
        norm2_last_ = total.change_norm2;
        stress_change_last_ = total.d_syy;
    }

private:
    double norm2_last_ = 0.0, norm2_before_ = 0.0;  // sum |correction|^2, last two sweeps
    double box_direction_ = 0.0, box_start_;
    double stress_direction_ = 0.0, stress_change_last_ = 0.0;
};

}  // namespace granular
