// The overlap correction: an existing overlap delta is removed at the rate
// overlap_correction * delta / dt, so after one step the overlap is
// (1 - overlap_correction) delta and the pair separates at that rate.
#include "test_helpers.hpp"

#include <gtest/gtest.h>

#include <string>

using namespace granular;
using granular::testing::cube;
using granular::testing::frozen_box;
using granular::testing::make_config;

class OverlapCorrection : public ::testing::TestWithParam<double> {};

TEST_P(OverlapCorrection, RemovesTheGivenFractionPerStep) {
    const double fraction = GetParam(), delta = 0.1, dt = 0.1;
    const Config cfg = make_config("[numerics]\ndt = 0.1\nstopping_rule = \"impulse\"\ntolerance = 1e-12\n"
                                   "max_sweeps = 100\n"
                                   "overlap_correction = " + std::to_string(fraction) + "\n",
                                   2, 0.5);
    Grains g;
    g.add(Vec3(10.0, 10.0, 10.0), 1.0);
    g.add(Vec3(12.0 - delta, 10.0, 10.0), 1.0);  // at rest, overlapping by delta
    Simulation s(cfg, g, cube(20.0));
    s.step(frozen_box());
    const Grains& after = s.grains();
    const double distance = (after.position[1] - after.position[0]).norm();
    EXPECT_NEAR(2.0 - distance, (1.0 - fraction) * delta, 1e-12);
    EXPECT_NEAR(after.velocity[1].x() - after.velocity[0].x(), fraction * delta / dt, 1e-12);
    EXPECT_NEAR(s.solver().max_overlap(), delta, 1e-12);  // measured before the step
}

INSTANTIATE_TEST_SUITE_P(Fractions, OverlapCorrection, ::testing::Values(0.0, 0.2, 0.5, 1.0));
