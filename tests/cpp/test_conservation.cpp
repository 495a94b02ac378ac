// Conservation laws and symmetries of the contact solve and the stepper.
#include "test_helpers.hpp"

#include <gtest/gtest.h>

#include <random>

using namespace granular;
using granular::testing::cube;
using granular::testing::frozen_box;
using granular::testing::impulse_rule;
using granular::testing::make_config;

namespace {

// A loose random gas with random velocities and spins in a periodic cube.
Grains random_grains(int n, double L, unsigned seed, double speed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    Grains g;
    while (static_cast<int>(g.size()) < n) {
        const Vec3 x(u(rng) * L, u(rng) * L, u(rng) * L);
        const double r = 1.0 + 0.3 * u(rng);
        bool ok = true;
        ShearedCell cell = cube(L);
        for (std::size_t j = 0; j < g.size() && ok; ++j) {
            const ImageShift k = cell.nearest_image(x, g.position[j]);
            ok = cell.branch(x, g.position[j], k).norm() > r + g.radius[j] + 0.01;
        }
        if (!ok) continue;
        g.add(x, r);
        g.velocity.back() = speed * Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
        g.spin.back() = speed * Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
    }
    return g;
}

double kinetic_energy(const Grains& g) {
    double e = 0.0;
    for (std::size_t i = 0; i < g.size(); ++i)
        e += 0.5 * g.mass(i) * g.velocity[i].squaredNorm() +
             0.5 / g.inv_inertia[i] * g.spin[i].squaredNorm();
    return e;
}

}  // namespace

TEST(Conservation, ContactSolveConservesMomentumAndDissipatesEnergy) {
    const double L = 12.0;
    Grains g = random_grains(80, L, 7, 2.0);
    const ShearedCell cell = cube(L);
    NeighborSearch search;
    std::vector<CandidatePair> pairs;
    search.find_pairs(cell, g.position, g.radius, 2.6 + 0.5, 0.5, pairs);
    ASSERT_GT(pairs.size(), 10u);
    FrictionField mu{0.4, 0.4, 1.0};
    ContactSolver solver;
    solver.build(cell, g, pairs, 0.5, mu, 0.1, 0.2, {});
    Vec3 p_before = Vec3::Zero();
    for (std::size_t i = 0; i < g.size(); ++i) p_before += g.mass(i) * g.velocity[i];
    const double e_before = kinetic_energy(g);
    ShearedCell c = cell;
    BarostatState off;
    off.enabled = false;
    const SolveStats st = solver.solve(c, g, off, 0.1, impulse_rule(1e-12, 10000));
    EXPECT_TRUE(st.converged);
    Vec3 p_after = Vec3::Zero();
    for (std::size_t i = 0; i < g.size(); ++i) p_after += g.mass(i) * g.velocity[i];
    EXPECT_NEAR((p_after - p_before).norm(), 0.0, 1e-12 * (1.0 + p_before.norm()));
    EXPECT_GT(solver.active_contacts(), 0);
    EXPECT_LE(kinetic_energy(g), e_before * (1.0 + 1e-12));
}

TEST(Conservation, AngularMomentumOfAnIsolatedTouchingPair) {
    // Touching spheres (zero gap): the contact point is common, so the
    // impulse pair exerts no net torque about the origin.
    Grains g;
    g.add(Vec3(5.0, 5.0, 5.0), 1.0);
    g.add(Vec3(5.0, 5.0, 5.0) + 2.3 * Vec3(0.6, 0.8, 0.0), 1.3);
    g.velocity[0] = Vec3(0.3, 0.4, -0.2);
    g.velocity[1] = Vec3(-0.5, -0.3, 0.6);
    g.spin[0] = Vec3(0.1, -0.7, 0.2);
    const ShearedCell cell = cube(30.0);
    auto angular = [](const Grains& gr) {
        Vec3 l = Vec3::Zero();
        for (std::size_t i = 0; i < gr.size(); ++i)
            l += gr.mass(i) * gr.position[i].cross(gr.velocity[i]) + gr.spin[i] / gr.inv_inertia[i];
        return l;
    };
    NeighborSearch search;
    std::vector<CandidatePair> pairs;
    search.find_pairs(cell, g.position, g.radius, 3.0, 0.3, pairs);
    ContactSolver solver;
    solver.build(cell, g, pairs, 0.3, FrictionField{0.3, 0.3, 1.0}, 0.1, 0.2, {});
    const Vec3 before = angular(g);
    ShearedCell c = cell;
    BarostatState off;
    off.enabled = false;
    solver.solve(c, g, off, 0.1, impulse_rule(1e-14, 100));
    ASSERT_GT(solver.active_contacts(), 0);
    EXPECT_NEAR((angular(g) - before).norm(), 0.0, 1e-12);
}

class Translation : public ::testing::TestWithParam<int> {};

TEST_P(Translation, ShiftingAllGrainsChangesNothing) {
    // Periodic x and z (and Lees–Edwards in y) make the cell translation
    // invariant in x and z: trajectories must be the same up to the shift.
    const int axis = GetParam();
    const double L = 12.0, shift = 3.7;
    const Config cfg =
        make_config("[numerics]\ndt = 0.05\nstopping_rule = \"impulse\"\ntolerance = 1e-13\nmax_sweeps = 20000\n", 60, 0.3);
    Grains a = random_grains(60, L, 11, 1.0);
    Grains b = a;
    ShearedCell cell = cube(L);
    cell.shear_offset = 1.3;
    for (std::size_t i = 0; i < b.size(); ++i) {
        b.position[i][axis] += shift;
        cell.wrap(b.position[i], b.velocity[i]);
    }
    Simulation sa(cfg, a, cell), sb(cfg, b, cell);
    StepControl c;
    c.barostat = false;  // shear on: the Lees–Edwards images move
    for (int s = 0; s < 40; ++s) {
        sa.step(c);
        sb.step(c);
    }
    double worst = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        const ImageShift k = sa.cell().nearest_image(sa.grains().position[i], sb.grains().position[i]);
        Vec3 d = sa.cell().branch(sa.grains().position[i], sb.grains().position[i], k);
        d[axis] += shift;
        d[axis] -= L * std::round(d[axis] / L);
        worst = std::max(worst, d.norm());
    }
    EXPECT_LT(worst, 1e-8);
}

INSTANTIATE_TEST_SUITE_P(XZ, Translation, ::testing::Values(0, 2));
