// The stress tensor against a hand computation:
//   sigma = (1/V) [sum_c b (x) R / dt + sum_i m_i dv_i (x) dv_i],
// b the branch vector from j's image to i (gap included), R the impulse on i,
// dv the velocity relative to the streaming velocity of the grain's layer.
// The numbers are asymmetric on purpose, so that a transposed b (x) R, a
// branch of r_i + r_j instead of the true distance, a missing 1/dt or 1/V or
// a wrong layer's streaming velocity all change the result.
#include "test_helpers.hpp"

#include <gtest/gtest.h>

using namespace granular;
using granular::testing::cube;

namespace {
// A solver holding one contact (0, 1) with image k and impulse R, given via
// the warm start (build copies matched impulses).
ContactSolver one_contact(const ShearedCell& cell, const Grains& g, const ImageShift& k,
                          const Vec3& R) {
    ContactSolver solver;
    solver.build(cell, g, {CandidatePair{0, 1, k}}, 1.0, FrictionField{}, 0.1, 0.2,
                 {WarmStartEntry{0, 1, k, R}});
    return solver;
}
}  // namespace

TEST(StressTensor, ContactAndKineticPartsMatchTheHandComputation) {
    const ShearedCell cell = cube(10.0);  // V = 1000
    Grains g;                             // density 1, r = 1: m = 4 pi / 3
    g.add(Vec3(6.0, 5.8, 5.0), 1.0);
    g.add(Vec3(4.0, 5.0, 5.0), 1.0);      // b = (2, 0.8, 0), |b| = 2.154: a gap
    g.velocity[0] = Vec3(0.5, 0.2, -0.1);
    g.velocity[1] = Vec3(-0.3, 0.0, 0.4);
    const ContactSolver solver = one_contact(cell, g, ImageShift{}, Vec3(0.3, -0.2, 0.1));
    // Two streaming layers; both grains are in layer 1 (y / Ly >= 0.5), where
    // the streaming velocity is 0.1: dv_0 = (0.4, 0.2, -0.1), dv_1 = (-0.4, 0, 0.4).
    const Mat3 s = stress_tensor(solver, g, cell, 0.1, {0.0, 0.1});
    // b (x) R / dt = [[6, -4, 2], [2.4, -1.6, 0.8], [0, 0, 0]];
    // sum dv (x) dv = [[.32, .08, -.2], [.08, .04, -.02], [-.2, -.02, .17]] times m.
    const double expected[3][3] = {{0.007340412866, -0.003664896784, 0.001162241959},
                                   {0.002735103216, -0.001432448392, 0.0007162241959},
                                   {-0.000837758041, -8.37758041e-05, 0.0007120943348}};
    for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b)
            EXPECT_NEAR(s(a, b), expected[a][b], 1e-12) << "sigma(" << a << ", " << b << ")";
}

TEST(StressTensor, BranchAcrossTheLeesEdwardsBoundaryUsesTheShiftedImage) {
    ShearedCell cell = cube(10.0);
    cell.shear_offset = 3.0;
    Grains g;
    g.add(Vec3(5.0, 0.5, 5.0), 1.0);
    g.add(Vec3(6.5, 8.6, 5.0), 1.0);  // image below at (6.5 - 3, 8.6 - 10): b = (1.5, 1.9, 0)
    const ImageShift k = cell.nearest_image(g.position[0], g.position[1]);
    ASSERT_EQ(k, (ImageShift{0, -1, 0}));
    const ContactSolver solver = one_contact(cell, g, k, Vec3(0.0, 0.5, -0.2));
    // Grains at rest: only b (x) R / (dt V); e.g. sigma_xy = 1.5 * 0.5 / (0.1 * 1000).
    const Mat3 s = stress_tensor(solver, g, cell, 0.1, {0.0});
    EXPECT_NEAR(s(0, 1), 0.0075, 1e-14);
    EXPECT_NEAR(s(1, 1), 0.0095, 1e-14);
    EXPECT_NEAR(s(1, 2), -0.0038, 1e-14);
    EXPECT_NEAR(s(0, 2), -0.003, 1e-14);
    EXPECT_NEAR(s(1, 0), 0.0, 1e-14);
    EXPECT_NEAR(s(2, 2), 0.0, 1e-14);
}
