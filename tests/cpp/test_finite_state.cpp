// A blown-up state ends the run with a one-line error naming the step; it
// never hangs (an infinite coordinate made the periodic wrap loop forever)
// and never casts a non-finite number to an integer.
#include "test_helpers.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

using namespace granular;
using granular::testing::cube;
using granular::testing::make_config;

namespace {

Grains two_touching() {
    Grains g;
    g.add(Vec3(10.0, 10.0, 10.0), 1.0);
    g.add(Vec3(10.0, 12.0, 10.0), 1.0);
    return g;
}

// The error message of constructing and stepping, or "" if none.
std::string failure_of(Grains g) {
    try {
        Simulation s(make_config("[numerics]\ndt = 0.1\n"), std::move(g), cube(20.0));
        for (int k = 0; k < 3; ++k) s.step(granular::testing::frozen_box());
    } catch (const std::runtime_error& e) {
        return e.what();
    }
    return "";
}

}  // namespace

TEST(FiniteState, FiniteStateRuns) { EXPECT_EQ(failure_of(two_touching()), ""); }

TEST(FiniteState, NanVelocityFails) {
    Grains g = two_touching();
    g.velocity[1].y() = std::nan("");
    const std::string e = failure_of(g);
    EXPECT_NE(e.find("not finite"), std::string::npos) << e;
}

TEST(FiniteState, NanSpinFails) {
    Grains g = two_touching();
    g.spin[0].z() = std::nan("");
    EXPECT_NE(failure_of(g).find("not finite"), std::string::npos);
}

TEST(FiniteState, InfiniteCoordinateFailsInsteadOfHanging) {
    Grains g = two_touching();
    g.position[0].y() = std::numeric_limits<double>::infinity();
    EXPECT_NE(failure_of(g).find("not finite"), std::string::npos);
}

// A state that is finite at the start but overflows within a step: caught
// by the per-step check (the momentum sum and the moved coordinates), with
// the step named.
TEST(FiniteState, OverflowDuringARunFailsAtThatStep) {
    Grains g = two_touching();
    g.velocity[0].x() = 1e308;
    const std::string e = failure_of(g);
    EXPECT_NE(e.find("not finite"), std::string::npos) << e;
    EXPECT_NE(e.find("at step 0"), std::string::npos) << e;
}

TEST(FiniteState, WrapLeavesANonFiniteCoordinateAndReturns) {
    const ShearedCell c = cube(10.0);
    Vec3 x(1.0, std::numeric_limits<double>::infinity(), 1.0), v = Vec3::Zero();
    const WrapCount w = c.wrap(x, v);  // returns (before: never)
    EXPECT_EQ(w[1], 0);
}
