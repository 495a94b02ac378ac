// The per-layer columns of profile.csv (phi, tau = -sigma_xy/sigma_yy,
// syy = sigma_yy/p, vx) against a hand computation on two layers.
// Phi counts exact sphere-slab volumes; a contact's b (x) R is shared among
// the layers its branch crosses in proportion to the length inside each;
// kinetic stress goes to the layer of the grain's centre.
#include "test_helpers.hpp"

#include <gtest/gtest.h>

using namespace granular;

TEST(LayerProfile, PhiTauAndSyyColumnsMatchTheHandComputation) {
    ShearedCell cell;
    cell.Lx = cell.Lz = 10.0;
    cell.Ly = 20.0;  // two layers of height 10, volume 1000 each
    cell.v_shear = 1.0;
    Grains g;  // r = 1, m = 4 pi / 3
    g.add(Vec3(5.0, 8.8, 5.0), 1.0);   // layer 0
    g.add(Vec3(5.6, 10.75, 5.0), 1.0);  // centre in layer 1; 0.25 of height below y = 10
    g.add(Vec3(5.0, 15.0, 5.0), 1.0);  // layer 1
    g.velocity[0] = Vec3(0.3, 0.2, 0.0);
    g.velocity[1] = Vec3(-0.1, -0.4, 0.0);
    g.velocity[2] = Vec3(0.5, 0.0, 0.0);
    // Contact (0, 1): b = (-0.6, -1.95, 0) from y = 10.75 to 8.8, i.e. 1.2 / 1.95
    // of it in layer 0; impulse on grain 0 (pushed down, dragged in +x).
    ContactSolver solver;
    const ImageShift k{};
    solver.build(cell, g, {CandidatePair{0, 1, k}}, 1.0, FrictionField{}, 0.1, 0.2,
                 {WarmStartEntry{0, 1, k, Vec3(0.05, -0.3, 0.0)}});
    LayerProfile profile(2);
    // Streaming velocities 0 and 0.2: dv = (0.3, 0.2), (-0.3, -0.4), (0.3, 0).
    // A weight other than 1 must not matter: the columns are weighted means.
    profile.accumulate(g, cell, solver, 0.1, {0.0, 0.2}, 2.0);
    const auto rows = profile.rows(0.01);
    ASSERT_EQ(rows.size(), 2u);
    // Contact: sxy = b_y R_x / (dt V_layer) = -9.75e-4, syy = 5.85e-3, shared
    // 0.615385 / 0.384615. Kinetic: layer 0 gets m (0.06, 0.04) / 1000, layer 1
    // m (0.12, 0.16) / 1000.
    EXPECT_NEAR(rows[0].tau, 0.09254620081506741, 1e-12);
    EXPECT_NEAR(rows[1].tau, -0.04371431524224844, 1e-12);
    EXPECT_NEAR(rows[0].syy, 0.37675516081914556, 1e-12);
    EXPECT_NEAR(rows[1].syy, 0.29202064327658217, 1e-12);
    // Phi: grain 1's cap below y = 10 (height 0.25) has volume 0.17998708.
    EXPECT_NEAR(rows[0].phi, 0.004368777283898307, 1e-14);
    EXPECT_NEAR(rows[1].phi, 0.008197593330460865, 1e-14);
    // Mass-weighted vx over v_shear, by centre: 0.3 and (-0.1 + 0.5) / 2.
    EXPECT_NEAR(rows[0].vx_over_vshear, 0.3, 1e-14);
    EXPECT_NEAR(rows[1].vx_over_vshear, 0.2, 1e-14);
    EXPECT_DOUBLE_EQ(rows[0].y_frac, 0.25);
    EXPECT_DOUBLE_EQ(rows[1].y_frac, 0.75);
}
