#pragma once
// A grain's velocity and spin side by side in one cache line: the layout the
// Gauss–Seidel sweeps work on.
//
// The grains keep velocity and spin in two arrays of three doubles, so one
// row update touches a grain's data in two to four cache lines (a 24-byte
// entry straddles two lines a quarter of the time). With two threads, a
// grain on the boundary between their strips moves between the cores after
// every half-sweep, and each of those lines moves with it. ContactSolver::solve
// therefore packs velocity and spin into one aligned 64-byte entry per grain
// before the sweeps and unpacks them after: the same numbers, in one line.
// The line's last two doubles carry the grain's 1/m and R/I, which do not
// change during a solve: the vector kernel, which reads the whole line to
// get velocity and spin, gets them with it instead of from each row.
#include "granular/vec3.hpp"

namespace granular {

struct alignas(64) GrainMotion {
    double v[3];
    double w[3];
    // Constants of the solve. The conjugate-gradient move, which runs over
    // all eight doubles, leaves them as they are (their change over a sweep
    // is zero, so is their direction).
    double inv_mass, spin_gain;
};
static_assert(sizeof(GrainMotion) == 64, "one grain, one cache line");

// Doubles per grain in a flat view of a GrainMotion array, and where v, w,
// 1/m and R/I start.
inline constexpr int kMotionStride = 8;
inline constexpr int kMotionSpin = 3;
inline constexpr int kMotionInvMass = 6;
inline constexpr int kMotionSpinGain = 7;

// The three doubles at `offset` (0: velocity, kMotionSpin: spin) of grain g.
inline double* components(GrainMotion* a, int g, int offset) {
    return reinterpret_cast<double*>(a + g) + offset;
}
inline const double* components(const GrainMotion* a, int g, int offset) {
    return reinterpret_cast<const double*>(a + g) + offset;
}

// The conjugate-gradient move of one double of a grain's entry
// (ContactSolver::solve): p <- beta p + (change over the last sweep),
// m <- m + beta p_old, and m0 <- m, the start of the next sweep.
inline void conjugate_move(double* __restrict m, double* __restrict p, double* __restrict m0,
                           double beta) {
    const double move = beta * *p;
    *p = move + (*m - *m0);
    *m += move;
    *m0 = *m;
}

// The same move of a whole entry. Every caller moves a grain through these
// two functions, so that a grain gets the same numbers whichever loop moves
// it (the compiler contracts the expression the same way in each).
inline void conjugate_move(GrainMotion& m, GrainMotion& p, GrainMotion& m0, double beta) {
    double* const __restrict a = reinterpret_cast<double*>(&m);
    double* const __restrict b = reinterpret_cast<double*>(&p);
    double* const __restrict c = reinterpret_cast<double*>(&m0);
#pragma omp simd
    for (int d = 0; d < kMotionStride; ++d) conjugate_move(a + d, b + d, c + d, beta);
}

inline Eigen::Map<Vec3> velocity_of(GrainMotion& m) { return Eigen::Map<Vec3>(m.v); }
inline Eigen::Map<Vec3> spin_of(GrainMotion& m) { return Eigen::Map<Vec3>(m.w); }
inline Eigen::Map<const Vec3> velocity_of(const GrainMotion& m) {
    return Eigen::Map<const Vec3>(m.v);
}
inline Eigen::Map<const Vec3> spin_of(const GrainMotion& m) {
    return Eigen::Map<const Vec3>(m.w);
}

}  // namespace granular
