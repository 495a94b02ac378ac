// The velocity-space residual (contact_residual.hpp) of hand-built two- and
// three-grain contact problems against the values worked out by hand, and
// the counting of steps that stop at max_sweeps.
#include "test_helpers.hpp"

#include "granular/run_output.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <sstream>

using namespace granular;
using granular::testing::cube;
using granular::testing::make_config;

namespace {

// Grains of radius 1 stacked along y at x = z = 10, touching (gap 0), each
// with the given velocity; rows of every touching pair, with the impulses
// `warm` (matched by pair) and friction mu.
struct Stack {
    Grains grains;
    ShearedCell cell = cube(40.0);
    ContactSolver solver;
    double mass = 0.0;
};

Stack stack(const std::vector<Vec3>& velocities, double mu,
            const std::vector<WarmStartEntry>& warm = {}) {
    Stack s;
    for (std::size_t k = 0; k < velocities.size(); ++k) {
        s.grains.add(Vec3(10.0, 10.0 + 2.0 * static_cast<double>(k), 10.0), 1.0);
        s.grains.velocity[k] = velocities[k];
    }
    s.mass = s.grains.mass(0);
    std::vector<CandidatePair> pairs;
    for (int k = 0; k + 1 < static_cast<int>(velocities.size()); ++k) pairs.push_back({k, k + 1, {}});
    FrictionField friction;
    friction.mu_lower = friction.mu_upper = mu;
    s.solver.build(s.cell, s.grains, pairs, 0.1, friction, 0.1, 0.2, warm);
    return s;
}

// A 250-grain packing to be prepared and sheared to a strain of 0.02.
Simulation short_shear(double friction, double inertia, int max_sweeps) {
    const std::string text =
        "[grains]\ncount = 250\nradius_min = 1.0\nradius_max = 1.3\nseed = 4\n"
        "[contact]\nfriction = " + std::to_string(friction) +
        "\n[drive]\npressure = 1.0\ninertia = " + std::to_string(inertia) +
        "\nstrain = 0.02\ntransient = 0\n[numerics]\npreparation_time = 20\nmax_sweeps = " +
        std::to_string(max_sweeps) + "\n[output]\nlayers = 10\nsample_strain = 0.005\n";
    return Simulation(parse_config(text, "test"));
}

// The normal of a row (i below j) points from j to i: -y.
const Vec3 kDown(0.0, -1.0, 0.0);

}  // namespace

// Two spheres, no impulse yet, the upper one approaching at 1 with a slip of
// 0.2 in x. For solid spheres a_n = 2/m and a_t = a_n + 2 (5/2)/m = 7/m.
// Sticking (0.2/a_t < mu/a_n): the local solve removes the whole relative
// velocity, so |r| = |u| = sqrt(1 + 0.2^2).
TEST(ContactResidual, TwoGrainsStickingResidualIsTheRelativeVelocity) {
    Stack s = stack({Vec3::Zero(), Vec3(0.2, -1.0, 0.0)}, 0.5);
    ASSERT_EQ(s.solver.rows().size(), 1u);
    const ContactResidual r = s.solver.velocity_residual(s.cell, s.grains);
    EXPECT_EQ(r.contacts, 1);
    EXPECT_NEAR(r.max, std::sqrt(1.04), 1e-12);
    EXPECT_NEAR(r.rms(), std::sqrt(1.04), 1e-12);
}

// The same with mu = 0.05: the tangential impulse is cut to mu R_n =
// 0.05 m / 2, whose velocity is a_t 0.025 m = 0.175 (not the full 0.2).
TEST(ContactResidual, TwoGrainsSlidingResidualStopsAtTheCone) {
    Stack s = stack({Vec3::Zero(), Vec3(0.2, -1.0, 0.0)}, 0.05);
    const ContactResidual r = s.solver.velocity_residual(s.cell, s.grains);
    EXPECT_NEAR(r.max, std::sqrt(1.0 + 0.175 * 0.175), 1e-12);
}

// A solved contact has no residual.
TEST(ContactResidual, SolvedTwoGrainContactHasNone) {
    Stack s = stack({Vec3::Zero(), Vec3(0.2, -1.0, 0.0)}, 0.5);
    BarostatState off;
    off.enabled = false;
    const SolveStats st = s.solver.solve(s.cell, s.grains, off, 0.1,
                                         granular::testing::impulse_rule(1e-14, 100));
    ASSERT_TRUE(st.converged);
    const ContactResidual r = s.solver.velocity_residual(s.cell, s.grains);
    EXPECT_EQ(r.contacts, 1);
    EXPECT_LT(r.max, 1e-12);
}

// Three grains. Lower contact (0, 1): an impulse q = 0.1 m along its normal
// while grain 0 moves away at 1: the solve would drop the impulse, whose
// velocity is a_n q = 0.2. Upper contact (1, 2): no impulse, grain 2
// approaching at 1: |r| = 1. Both count, rms = sqrt((0.04 + 1) / 2).
TEST(ContactResidual, ThreeGrainsOpeningAndApproachingContacts) {
    const std::vector<Vec3> v = {Vec3(0.0, -1.0, 0.0), Vec3::Zero(), Vec3(0.0, -1.0, 0.0)};
    // The mass is that of a radius-1 sphere of unit density, as in stack().
    const double m = 4.0 / 3.0 * M_PI;
    const std::vector<WarmStartEntry> warm = {{0, 1, ImageShift{}, 0.1 * m * kDown}};
    Stack s = stack(v, 0.5, warm);
    ASSERT_NEAR(s.mass, m, 1e-12);
    ASSERT_EQ(s.solver.rows().size(), 2u);
    std::vector<double> per_row;
    const ContactResidual r = s.solver.velocity_residual(s.cell, s.grains, &per_row);
    EXPECT_EQ(r.contacts, 2);
    EXPECT_NEAR(r.max, 1.0, 1e-12);
    EXPECT_NEAR(r.rms(), std::sqrt((0.04 + 1.0) / 2.0), 1e-12);
    for (std::size_t k = 0; k < s.solver.rows().size(); ++k) {
        const ContactRow& c = s.solver.rows()[k];
        EXPECT_NEAR(per_row[k], c.i == 0 ? 0.2 : 1.0, 1e-12);
    }
}

// A contact that stays open with no impulse is not a contact of the rms:
// grains at rest side by side, the lower one carrying a solved impulse of
// zero velocity change (u = 0, R_n > 0 stays).
TEST(ContactResidual, OpenRowsDoNotDiluteTheRms) {
    const double m = 4.0 / 3.0 * M_PI;
    const std::vector<WarmStartEntry> warm = {{1, 2, ImageShift{}, 0.3 * m * kDown}};
    Stack s = stack({Vec3::Zero(), Vec3::Zero(), Vec3::Zero()}, 0.5, warm);
    const ContactResidual r = s.solver.velocity_residual(s.cell, s.grains);
    EXPECT_EQ(r.contacts, 1);  // (1, 2) carries an impulse, (0, 1) stays open
    EXPECT_NEAR(r.max, 0.0, 1e-14);
}

// A step stopped by max_sweeps is counted as capped (and a shear step as a
// capped shear step), and summary.json reports the capped fraction.
TEST(ContactResidual, CappedShearStepsAreCountedAndReported) {
    Simulation sim = short_shear(0.5, 1e-2, 3);
    while (sim.phase() == Simulation::Phase::Preparation) sim.advance();
    const long long prepared = sim.unconverged_steps();
    EXPECT_EQ(sim.shear_steps(), 0);
    while (sim.phase() != Simulation::Phase::Done) sim.advance();
    ASSERT_GT(sim.shear_steps(), 0);
    // Three sweeps never meet the impulse rule on a dense frictional packing.
    EXPECT_EQ(sim.capped_shear_steps(), sim.shear_steps());
    EXPECT_EQ(sim.unconverged_steps() - prepared, sim.shear_steps());
    RunInfo info;
    const nlohmann::json j = nlohmann::json::parse(summary_json(sim, info));
    EXPECT_DOUBLE_EQ(j.at("capped_fraction").get<double>(), 1.0);
    EXPECT_EQ(j.at("shear_steps").get<long long>(), sim.shear_steps());
    // Unconverged steps leave a residual, reported per sample.
    EXPECT_GT(sim.samples().back().velocity_residual_rms, 0.0);
    EXPECT_GE(sim.samples().back().velocity_residual_max,
              sim.samples().back().velocity_residual_rms);
    EXPECT_GT(j.at("velocity_residual").at("rms").at("p50").get<double>(), 0.0);
}

// The same run with enough sweeps: no shear step capped.
TEST(ContactResidual, ConvergedShearStepsAreNotCapped) {
    Simulation sim = short_shear(0.2, 2e-2, 5000);
    while (sim.phase() != Simulation::Phase::Done) sim.advance();
    EXPECT_GT(sim.shear_steps(), 0);
    EXPECT_EQ(sim.capped_shear_steps(), 0);
}
