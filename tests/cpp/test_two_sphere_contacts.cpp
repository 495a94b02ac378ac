// Two spheres in a large box: head-on and oblique contacts through the whole
// step (search, contact rows, Gauss–Seidel, position update).
#include "test_helpers.hpp"

#include <gtest/gtest.h>

using namespace granular;
using granular::testing::cube;
using granular::testing::frozen_box;
using granular::testing::make_config;

namespace {

Simulation two_spheres(const Vec3& lower_velocity, const Vec3& upper_velocity, double gap,
                       double friction) {
    const Config cfg = make_config("[numerics]\ndt = 0.1\nstopping_rule = \"impulse\"\ntolerance = 1e-12\nmax_sweeps = 100\n", 2,
                                   friction);
    Grains g;
    g.add(Vec3(10.0, 10.0, 10.0), 1.0);
    g.add(Vec3(10.0, 12.0 + gap, 10.0), 1.0);
    g.velocity[0] = lower_velocity;
    g.velocity[1] = upper_velocity;
    return Simulation(cfg, g, cube(20.0));
}

// Velocity of the contact point of grain 1 relative to grain 0 (normal +y).
Vec3 contact_slip(const Simulation& s) {
    const Grains& g = s.grains();
    const Vec3 n(0.0, 1.0, 0.0);
    return (g.velocity[1] + g.spin[1].cross(-1.0 * n)) - (g.velocity[0] + g.spin[0].cross(n));
}

}  // namespace

TEST(TwoSpheres, HeadOnApproachClosesTheGapAndStops) {
    Simulation s = two_spheres(Vec3::Zero(), Vec3(0.0, -1.0, 0.0), 0.05, 0.5);
    s.step(frozen_box());
    const Grains& g = s.grains();
    EXPECT_NEAR((g.position[1] - g.position[0]).norm(), 2.0, 1e-12);  // just touching
    // Perfectly inelastic: both move together afterwards... relative normal
    // velocity equals -gap/dt during the step.
    EXPECT_NEAR(contact_slip(s).y(), -0.5, 1e-12);
    EXPECT_NEAR(contact_slip(s).x(), 0.0, 1e-12);
    // Second step: touching and still approaching -> relative velocity zero.
    s.step(frozen_box());
    EXPECT_NEAR(contact_slip(s).y(), 0.0, 1e-12);
    EXPECT_NEAR((s.grains().position[1] - s.grains().position[0]).norm(), 2.0, 1e-12);
}

TEST(TwoSpheres, FarApartFeelNothing) {
    Simulation s = two_spheres(Vec3::Zero(), Vec3(0.0, -0.1, 0.0), 0.5, 0.5);
    s.step(frozen_box());
    EXPECT_NEAR(contact_slip(s).y(), -0.1, 1e-14);
}

TEST(TwoSpheres, ObliqueContactSticksWhenFrictionSuffices) {
    // Touching, approaching at 1 with a tangential slip of 0.2: R_n = 1/a_n
    // per unit mass, sticking needs 0.2/a_t < mu R_n.
    Simulation s = two_spheres(Vec3::Zero(), Vec3(0.2, -1.0, 0.0), 0.0, 0.5);
    s.step(frozen_box());
    EXPECT_NEAR(contact_slip(s).norm(), 0.0, 1e-12);
    const Vec3 R = s.solver().rows().at(0).impulse;  // on grain 0 (i) from grain 1
    EXPECT_LT(std::hypot(R.x(), R.z()), 0.5 * std::abs(R.y()));
}

TEST(TwoSpheres, ObliqueContactSlidesOnTheCone) {
    const double mu = 0.05;
    Simulation s = two_spheres(Vec3::Zero(), Vec3(0.3, -1.0, 0.4), 0.0, mu);
    const double m = s.grains().mass(0);
    s.step(frozen_box());
    const Vec3 R = s.solver().rows().at(0).impulse;
    const double rn = std::abs(R.y());
    EXPECT_NEAR(rn, 1.0 / (2.0 / m), 1e-9);  // a_n = 2/m, u_n = -1
    EXPECT_NEAR(std::hypot(R.x(), R.z()), mu * rn, 1e-12);
    // Friction on grain 0 drags it along the slip of grain 1 (+x, +z).
    EXPECT_NEAR(R.x() / R.z(), 0.3 / 0.4, 1e-9);
    EXPECT_GT(R.x(), 0.0);
    // Still sliding afterwards, in the same direction.
    const Vec3 slip = contact_slip(s);
    EXPECT_GT(slip.x(), 0.0);
    EXPECT_NEAR(slip.x() / slip.z(), 0.75, 1e-9);
}
