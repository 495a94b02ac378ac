// Measurement helpers against exact answers.
#include "granular/observables.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace granular;

TEST(Observables, SphereSlabVolumesAddUpToTheSphere) {
    const double r = 1.3, pi = 3.14159265358979323846;
    double total = 0.0;
    for (int q = -5; q < 5; ++q) total += sphere_slab_volume(r, 0.37 * q - 0.1, 0.37 * (q + 1) - 0.1);
    EXPECT_NEAR(total, 4.0 / 3.0 * pi * r * r * r, 1e-12);
    EXPECT_NEAR(sphere_slab_volume(r, 0.0, 5.0), 2.0 / 3.0 * pi * r * r * r, 1e-12);  // hemisphere
    EXPECT_EQ(sphere_slab_volume(r, 2.0, 3.0), 0.0);
}

TEST(Observables, BlockAverageOfIndependentSamples) {
    std::mt19937 rng(1);
    std::normal_distribution<double> g(2.0, 0.5);
    std::vector<double> x(4096);
    for (double& v : x) v = g(rng);
    const MeanWithError m = block_average(x);
    EXPECT_NEAR(m.mean, 2.0, 4 * 0.5 / 64.0);
    EXPECT_NEAR(m.err, 0.5 / 64.0, 0.5 * 0.5 / 64.0);
}

TEST(Observables, BlockAverageSeesCorrelations) {
    // Each value repeated 64 times: the honest error is 8x the naive one.
    std::mt19937 rng(2);
    std::normal_distribution<double> g(0.0, 1.0);
    std::vector<double> x;
    for (int b = 0; b < 128; ++b) {
        const double v = g(rng);
        for (int k = 0; k < 64; ++k) x.push_back(v);
    }
    const MeanWithError m = block_average(x);
    EXPECT_GT(m.err, 0.6 / std::sqrt(128.0));
}

namespace {
// A 10 x 20 x 10 cell sheared at v_shear = 0.8.
ShearedCell test_cell() {
    ShearedCell cell;
    cell.Lx = cell.Lz = 10.0;
    cell.Ly = 20.0;
    cell.v_shear = 0.8;
    return cell;
}
}  // namespace

TEST(Observables, LinearVelocityProfileGivesUnitShearRateRatio) {
    const ShearedCell cell = test_cell();
    Grains g;
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int i = 0; i < 4000; ++i) {
        g.add(Vec3(10 * u(rng), 20 * u(rng), 10 * u(rng)), 0.3);
        g.velocity.back().x() = cell.v_shear * (g.position.back().y() / cell.Ly - 0.5);
    }
    ContactSolver none;
    LayerProfile p(10);
    const std::vector<double> stream(10, 0.0);
    p.accumulate(g, cell, none, 0.1, stream, 1.0);
    for (const auto& row : p.rows(1.0)) EXPECT_NEAR(row.shear_rate_ratio, 1.0, 0.05);
}

namespace {
// Grains of radius 0.3 at random positions in a 10 x 20 x 10 cell.
Grains random_grains(std::mt19937& rng, int n) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    Grains g;
    for (int i = 0; i < n; ++i) g.add(Vec3(10 * u(rng), 20 * u(rng), 10 * u(rng)), 0.3);
    return g;
}
}  // namespace

TEST(Observables, LayerErrorsAreTheStandardErrorOfIndependentConfigurations) {
    // 1000 independent configurations (more than kMaxBlocks, so blocks merge):
    // each layer's error must be the plain standard error of its per-call
    // solid fraction, and the totals the mean of the calls.
    const ShearedCell cell = test_cell();
    ContactSolver none;
    const int layers = 8, calls = 1000;
    const std::vector<double> stream(layers, 0.0);
    LayerProfile p(layers);
    std::vector<std::vector<double>> phi(layers);
    std::mt19937 rng(4);
    for (int c = 0; c < calls; ++c) {
        const Grains g = random_grains(rng, 300);
        LayerProfile one(layers);
        one.accumulate(g, cell, none, 0.1, stream, 0.5);
        const auto r = one.rows(1.0);
        for (int l = 0; l < layers; ++l) phi[l].push_back(r[l].phi);
        p.accumulate(g, cell, none, 0.1, stream, 0.5);
    }
    EXPECT_LE(p.closed_blocks(), LayerProfile::kMaxBlocks);
    EXPECT_GE(p.closed_blocks(), LayerProfile::kMaxBlocks / 2);
    const auto rows = p.rows(1.0);
    const auto errs = p.row_errors(1.0);
    for (int l = 0; l < layers; ++l) {
        double mean = 0.0, var = 0.0;
        for (double v : phi[l]) mean += v;
        mean /= calls;
        for (double v : phi[l]) var += (v - mean) * (v - mean);
        const double se = std::sqrt(var / (calls - 1) / calls);
        EXPECT_NEAR(rows[l].phi, mean, 1e-12);
        EXPECT_GT(errs[l].phi, 0.7 * se);
        EXPECT_LT(errs[l].phi, 1.5 * se);
        EXPECT_TRUE(std::isfinite(errs[l].shear_rate_ratio));
    }
}

TEST(Observables, LayerErrorsNeedTwoBlocks) {
    const ShearedCell cell = test_cell();
    ContactSolver none;
    std::mt19937 rng(5);
    LayerProfile p(4);
    p.accumulate(random_grains(rng, 100), cell, none, 0.1, std::vector<double>(4, 0.0), 1.0);
    EXPECT_EQ(p.closed_blocks(), 1);
    for (const auto& e : p.row_errors(1.0)) EXPECT_TRUE(std::isnan(e.phi));
}
