// Friction by position (two-material cells): a contact takes the friction of
// the material its contact point lies in. The contact point is on the line
// of centres, halfway across the gap, so for unequal radii it is not the
// midpoint of the centres; the cell is periodic in y, so a contact point
// beyond Ly belongs to the bottom material.
#include "test_helpers.hpp"

#include <gtest/gtest.h>

using namespace granular;
using granular::testing::cube;
using granular::testing::impulse_rule;

namespace {
constexpr double kLower = 0.1, kUpper = 0.7;

FrictionField two_materials(double interface_fraction) {
    FrictionField f;
    f.mu_lower = kLower;
    f.mu_upper = kUpper;
    f.interface_fraction = interface_fraction;
    return f;
}

// The friction the solver gives the single contact between grain 0 (at
// y_i, radius r_i) and grain 1 (at y_j, radius r_j), both at x = z = 10.
double contact_friction(double y_i, double r_i, double y_j, double r_j, double Ly,
                        double interface_fraction = 0.5) {
    ShearedCell cell = cube(20.0);
    cell.Ly = Ly;
    Grains g;
    g.add(Vec3(10.0, y_i, 10.0), r_i);
    g.add(Vec3(10.0, y_j, 10.0), r_j);
    CandidatePair pair{0, 1, cell.nearest_image(g.position[0], g.position[1])};
    ContactSolver solver;
    solver.build(cell, g, {pair}, 1.0, two_materials(interface_fraction), 0.1, 0.2, {});
    return solver.rows().at(0).law.friction;
}
}  // namespace

TEST(FrictionByPosition, ContactPointHalfwayAcrossTheGapDecides) {
    // Interface at y = 10. Centres at 8.6 (r = 1.5) and 11.2 (r = 1.0): gap
    // 0.1, contact point 8.6 + 1.5 + 0.05 = 10.15, above the interface,
    // although the centres' midpoint (9.9) is below it.
    EXPECT_EQ(contact_friction(11.2, 1.0, 8.6, 1.5, 20.0), kUpper);
    // Radii swapped: contact point 8.6 + 1.0 + 0.05 = 9.65, below.
    EXPECT_EQ(contact_friction(11.2, 1.5, 8.6, 1.0, 20.0), kLower);
    // The labels i, j do not matter: the same geometry with the grains swapped.
    EXPECT_EQ(contact_friction(8.6, 1.5, 11.2, 1.0, 20.0), kUpper);
}

TEST(FrictionByPosition, InterfaceIsAFractionOfTheCurrentLy) {
    // Contact point at 10.15: above 0.5 Ly for Ly = 20, below it for Ly = 21
    // (interface at 10.5). System B's interface 0.7 Ly = 14 for Ly = 20.
    EXPECT_EQ(contact_friction(11.2, 1.0, 8.6, 1.5, 21.0), kLower);
    EXPECT_EQ(contact_friction(15.2, 1.0, 13.1, 1.0, 20.0, 0.7), kUpper);  // point 14.15
    EXPECT_EQ(contact_friction(14.8, 1.0, 12.75, 1.0, 20.0, 0.7), kLower);  // point 13.775
}

TEST(FrictionByPosition, AcrossTheLeesEdwardsBoundaryThePointIsWrapped) {
    // Grain 1 at the top is seen below the bottom (y - 20). Grain 0 at 0.6,
    // image of 1 at -1.45: gap 0.05, point -1.45 + 1.025 = -0.425, i.e. 19.575
    // of the periodic cell, in the upper material.
    EXPECT_EQ(contact_friction(0.6, 1.0, 18.55, 1.0, 20.0), kUpper);
    // Image at -1.35 with r = 1.5: point -1.35 + 1.525 = 0.175, the lower material.
    EXPECT_EQ(contact_friction(1.2, 1.0, 18.65, 1.5, 20.0), kLower);
}

TEST(FrictionByPosition, SlidingContactUsesItsMaterialsCoefficient) {
    // Grain 0 hits grain 1 head-on in y while sliding fast in x: the contact
    // slides, so |R_t| = mu R_n with the mu of the contact point's material.
    auto ratio = [](double y_i, double r_i, double y_j, double r_j) {
        ShearedCell cell = cube(20.0);
        Grains g;
        g.add(Vec3(10.0, y_i, 10.0), r_i);
        g.add(Vec3(10.0, y_j, 10.0), r_j);
        g.velocity[0] = Vec3(20.0, -3.0, 0.0);
        CandidatePair pair{0, 1, ImageShift{}};
        ContactSolver solver;
        solver.build(cell, g, {pair}, 1.0, two_materials(0.5), 0.1, 0.2, {});
        BarostatState off;
        off.enabled = false;
        solver.solve(cell, g, off, 0.1, impulse_rule(1e-12, 100));
        const Vec3 R = solver.rows().at(0).impulse;
        return std::hypot(R.x(), R.z()) / R.y();
    };
    EXPECT_NEAR(ratio(11.2, 1.0, 8.6, 1.5), kUpper, 1e-12);
    EXPECT_NEAR(ratio(11.2, 1.5, 8.6, 1.0), kLower, 1e-12);
}
