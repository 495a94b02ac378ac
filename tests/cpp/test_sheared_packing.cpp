// A small sheared polydisperse packing end to end: the steady-state averages
// must fall in windows set by the physics of dense frictional flow.
#include "granular/config.hpp"
#include "granular/observables.hpp"
#include "granular/simulation.hpp"

#include <gtest/gtest.h>

using namespace granular;

TEST(ShearedPacking, SteadyStateAveragesArePhysical) {
    const Config cfg = parse_config(
        "[grains]\ncount = 300\nradius_min = 1.0\nradius_max = 1.3\nseed = 5\n"
        "[contact]\nfriction = 0.2\n"
        "[drive]\npressure = 1.0\ninertia = 1e-2\nstrain = 2.5\ntransient = 0.7\n"
        "[numerics]\npreparation_time = 40\n[output]\nlayers = 30\n",
        "test");
    Simulation sim(cfg);
    std::vector<double> mu, phi, syy, sxx, szz;
    while (sim.phase() != Simulation::Phase::Done) {
        if (!sim.advance() || sim.strain() <= cfg.transient_strain() + cfg.output.sample_strain)
            continue;
        const Mat3& s = sim.last_sample().stress;
        mu.push_back(-0.5 * (s(0, 1) + s(1, 0)) / s(1, 1));
        phi.push_back(sim.last_sample().phi);
        syy.push_back(s(1, 1));
        sxx.push_back(s(0, 0) / s(1, 1));
        szz.push_back(s(2, 2) / s(1, 1));
    }
    const double m = block_average(mu).mean, f = block_average(phi).mean;
    // mu_eff: above the quasi-static plateau of mu = 0.2 spheres (~0.3) and far
    // below that of very rough ones; a rigid frictional flow at I = 1e-2.
    EXPECT_GT(m, 0.27);
    EXPECT_LT(m, 0.40);
    // Phi: dense but looser than random close packing (0.64), denser than
    // random loose packing of frictional spheres (~0.55).
    EXPECT_GT(f, 0.57);
    EXPECT_LT(f, 0.625);
    EXPECT_NEAR(block_average(syy).mean, 1.0, 0.03);
    EXPECT_NEAR(block_average(sxx).mean, 1.0, 0.1);
    const double zz = block_average(szz).mean;
    EXPECT_GT(zz, 0.75);
    EXPECT_LT(zz, 1.0);
    // Rigid grains: overlaps stay far below a diameter.
    EXPECT_LT(sim.max_overlap_seen() / cfg.mean_diameter(), 1e-3);
}
