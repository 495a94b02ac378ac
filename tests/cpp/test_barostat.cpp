// The Andersen-type barostat: from a dilute gas to a packing that holds the
// imposed sigma_yy on average, without an oscillation that grows.
#include "test_helpers.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

using namespace granular;

namespace {
double mean(const std::vector<double>& v, std::size_t from, std::size_t to) {
    double s = 0.0;
    for (std::size_t i = from; i < to; ++i) s += v[i];
    return s / static_cast<double>(to - from);
}
double stddev(const std::vector<double>& v, std::size_t from, std::size_t to) {
    const double m = mean(v, from, to);
    double s = 0.0;
    for (std::size_t i = from; i < to; ++i) s += (v[i] - m) * (v[i] - m);
    return std::sqrt(s / static_cast<double>(to - from));
}
}  // namespace

class Barostat : public ::testing::TestWithParam<double> {};

TEST_P(Barostat, ReachesAndHoldsTheTargetStress) {
    const double pressure = GetParam();
    // Three packings: the box of 150 grains fluctuates by single events, so
    // that one run's late fluctuation exceeds twice its earlier one in about
    // one seed of ten without any instability (seeds 1-10, 0.7.2 and 0.7.3);
    // an oscillation that grows does so in every run and by far more.
    std::vector<double> growth;
    for (const int seed : {3, 4, 5}) {
        // Density scaled with the pressure keeps I and the number of steps fixed.
        const std::string text =
            "[grains]\ncount = 150\nradius_min = 1.0\nradius_max = 1.3\ndensity = " +
            std::to_string(pressure) + "\nseed = " + std::to_string(seed) +
            "\n[contact]\nfriction = 0.3\n[drive]\npressure = " + std::to_string(pressure) +
            "\ninertia = 1e-2\nstrain = 1.2\n[numerics]\npreparation_time = 40\ntolerance = 1e-3\n"
            "[output]\nsample_strain = 0.02\nlayers = 10\n";
        Simulation sim(parse_config(text, "test"));
        const double L0 = sim.cell().Ly;
        while (sim.phase() == Simulation::Phase::Preparation) sim.advance();
        EXPECT_LT(sim.cell().Ly, 0.7 * L0) << "seed " << seed;  // the gas was compressed
        std::vector<double> syy, Ly;
        while (sim.phase() != Simulation::Phase::Done)
            if (sim.advance()) {
                syy.push_back(sim.last_sample().stress(1, 1));
                Ly.push_back(sim.last_sample().Ly);
            }
        const std::size_t n = syy.size(), half = n / 2;
        ASSERT_GE(n, 40u);
        // Time-averaged sigma_yy on target within 3 %.
        EXPECT_NEAR(mean(syy, half / 2, n) / pressure, 1.0, 0.03) << "seed " << seed;
        // A dense packing, not a gas.
        EXPECT_GT(sim.solid_fraction(), 0.55) << "seed " << seed;
        // The box's fluctuation in the second half against twice that of the
        // second quarter.
        growth.push_back(stddev(Ly, half, n) / (2.0 * stddev(Ly, half / 2, half) + 1e-3 * Ly.back()));
    }
    // No growing oscillation: below 1 in the typical run, and no run at 2.
    std::vector<double> sorted = growth;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_LT(sorted[1], 1.0) << "median growth of the box fluctuation";
    EXPECT_LT(sorted.back(), 2.0) << "largest growth of the box fluctuation";
}

INSTANTIATE_TEST_SUITE_P(Pressures, Barostat, ::testing::Values(1.0, 100.0));
