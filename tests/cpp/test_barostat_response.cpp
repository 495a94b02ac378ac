// The barostat's response, which a wrong coupling gain would change (the
// time average sigma_yy = p holds for any gain): M d2Ly/dt2 = A (sigma_yy - p).
#include "test_helpers.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace granular;

namespace {
constexpr double kPi = 3.14159265358979323846;

Config box_config(double pressure, double dt) {
    return parse_config("[grains]\ncount = 4\nradius_min = 1.0\n[contact]\nfriction = 0.3\n"
                        "[drive]\npressure = " + std::to_string(pressure) +
                            "\nshear_rate = 0.01\nstrain = 1\n[numerics]\ndt = " +
                            std::to_string(dt) + "\nstopping_rule = \"impulse\"\ntolerance = 1e-13\n"
                            "max_sweeps = 10000\n"
                            "[output]\nlayers = 1\n",
                        "test");
}

StepControl barostat_only() {
    StepControl c;
    c.shear = false;
    return c;
}
}  // namespace

TEST(BarostatResponse, PerturbedGasBoxOscillatesAtTheLinearisedFrequency) {
    // Four grains in separate x-z columns (they never meet), moving in y with
    // +-u: kinetic sigma_yy = K / (A Ly), K = sum m v_y^2 (velocities are kept
    // relative to the dilation, so K is constant). Equilibrium K / Ly0 = p A;
    // linearised: d2(dLy)/dt2 = -(p A / (M Ly0)) dLy, omega^2 = p A / (M Ly0).
    const double p = 0.01, dt = 0.1, Ly0 = 30.0, area = 400.0;
    const double m = 4.0 / 3.0 * kPi, M = 0.1 * 4.0 * m;  // barostat_mass 0.1 x total mass
    const double u = std::sqrt(p * area * Ly0 / (4.0 * m));
    ShearedCell cell;
    cell.Lx = cell.Lz = 20.0;
    const double eps = 0.01;
    cell.Ly = Ly0 * (1.0 + eps);
    Grains g;
    const double xz[4][2] = {{5, 5}, {15, 5}, {5, 15}, {15, 15}};
    for (int k = 0; k < 4; ++k) {
        g.add(Vec3(xz[k][0], 3.0 + 7.0 * k, xz[k][1]), 1.0);
        g.velocity.back().y() = (k % 2 ? -u : u);
    }
    Simulation s(box_config(p, dt), g, cell);
    const double omega = std::sqrt(p * area / (M * Ly0));
    const int period_steps = static_cast<int>(std::lround(2.0 * kPi / omega / dt));
    double worst = 0.0, lowest = 1e9;
    for (int n = 1; n <= period_steps; ++n) {
        s.step(barostat_only());
        const double linear = Ly0 * (1.0 + eps * std::cos(omega * n * dt));
        worst = std::max(worst, std::abs(s.cell().Ly - linear));
        lowest = std::min(lowest, s.cell().Ly);
    }
    EXPECT_EQ(s.solver().rows().size(), 0u);  // a gas: no contact ever
    // Within 5 % of the amplitude over a whole period (nonlinearity ~ eps);
    // a gain off by a factor 2 puts the half-period swing 70 % off.
    EXPECT_LT(worst, 0.05 * eps * Ly0);
    EXPECT_NEAR(lowest, Ly0 * (1.0 - eps), 0.05 * eps * Ly0);
}

TEST(BarostatResponse, ColumnOfGrainsStopsTheBoxWithTheHandComputedImpulses) {
    // Four touching grains stacked in y fill Ly = 8 (one contact across the
    // boundary). The box moves in at V0 = -0.5: the free box velocity is
    // V0 - dt p A / M; the contacts must bring it to 0, each carrying R with
    // sum_c R_y b_y / Ly = M (dt p A / M - V0), i.e. 8 R / 8 = M |V0| + dt p A.
    const double p = 1.0, dt = 0.01, area = 100.0, V0 = -0.5;
    const double m = 4.0 / 3.0 * kPi, M = 0.1 * 4.0 * m;
    ShearedCell cell;
    cell.Lx = cell.Lz = 10.0;
    cell.Ly = 8.0;
    cell.Ly_rate = V0;
    Grains g;
    for (int k = 0; k < 4; ++k) g.add(Vec3(5.0, 1.0 + 2.0 * k, 5.0), 1.0);
    Simulation s(box_config(p, dt), g, cell);
    const StepReport first = s.step(barostat_only());
    const double R = M * std::abs(V0) + dt * p * area;  // 1.837758
    ASSERT_EQ(s.solver().rows().size(), 4u);
    for (const ContactRow& c : s.solver().rows()) EXPECT_NEAR(std::abs(c.impulse.y()), R, 1e-9);
    EXPECT_NEAR(s.cell().Ly_rate, 0.0, 1e-9);
    EXPECT_NEAR(s.cell().Ly, 8.0, 1e-9);
    // sigma_yy = sum b_y R_y / (dt V) = 8 R / (dt 800): the impulsive stop.
    EXPECT_NEAR(first.stress(1, 1), R, 1e-8);
    // At rest afterwards: each contact carries exactly dt p A, sigma_yy = p.
    const StepReport second = s.step(barostat_only());
    for (const ContactRow& c : s.solver().rows())
        EXPECT_NEAR(std::abs(c.impulse.y()), dt * p * area, 1e-9);
    EXPECT_NEAR(second.stress(1, 1), p, 1e-8);
}
