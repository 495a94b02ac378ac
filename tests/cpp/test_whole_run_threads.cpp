// Whole runs as production runs them, large enough that every threaded part
// runs on a team (the parallel row build and neighbour search need 2000
// candidate pairs per thread, the per-grain loops and the step's sections
// 256 grains per thread) and long enough to rebuild the pair list and to
// wrap the Lees–Edwards offset: 1, 2 and 3 threads give the same bits, and a
// run interrupted by a checkpoint (in the preparation or in the shear) and
// resumed with another thread count is the uninterrupted run.
#include "test_helpers.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <map>
#include <sstream>

using namespace granular;

namespace {

Config whole_run_config() {
    return parse_config(
        "[grains]\ncount = 2200\nradius_min = 1.0\nradius_max = 1.3\nseed = 8\n"
        "[contact]\nfriction = 0.3\n[drive]\npressure = 1.0\ninertia = 5e-2\nstrain = 0.7\n"
        "transient = 0.1\n[numerics]\npreparation_time = 15\n[output]\nsample_strain = 0.05\n",
        "test");
}

bool same_bits(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(Vec3)) == 0;
}

bool same_state(const Simulation& a, const Simulation& b) {
    const Grains &ga = a.grains(), &gb = b.grains();
    if (!same_bits(ga.position, gb.position) || !same_bits(ga.velocity, gb.velocity) ||
        !same_bits(ga.spin, gb.spin))
        return false;
    if (a.cell().Ly != b.cell().Ly || a.cell().Ly_rate != b.cell().Ly_rate ||
        a.cell().shear_offset != b.cell().shear_offset || a.samples().size() != b.samples().size())
        return false;
    for (std::size_t k = 0; k < a.samples().size(); ++k) {
        const Sample &sa = a.samples()[k], &sb = b.samples()[k];
        if (std::memcmp(sa.stress.data(), sb.stress.data(), 9 * sizeof(double)) != 0 ||
            sa.phi != sb.phi || sa.velocity_residual_rms != sb.velocity_residual_rms ||
            sa.velocity_residual_max != sb.velocity_residual_max)
            return false;
    }
    return a.steps() == b.steps() && a.capped_shear_steps() == b.capped_shear_steps();
}

struct WholeRun {
    Simulation sim;
    int offset_wraps = 0;
};

// Runs `sim` to the end, counting the wraps of the shear offset.
void finish(WholeRun& run) {
    double last = run.sim.cell().shear_offset;
    while (run.sim.phase() != Simulation::Phase::Done) {
        run.sim.advance();
        if (run.sim.cell().shear_offset < last) ++run.offset_wraps;
        last = run.sim.cell().shear_offset;
    }
}

const WholeRun& uninterrupted(int threads) {
    static std::map<int, WholeRun> runs;
    auto it = runs.find(threads);
    if (it == runs.end()) {
        WholeRun run{Simulation(whole_run_config())};
        run.sim.set_threads(threads);
        finish(run);
        it = runs.emplace(threads, std::move(run)).first;
    }
    return it->second;
}

// Interrupted where `stop_here` first holds (checked after every step),
// saved, loaded into a fresh simulation, resumed on `resume_threads`.
template <class Stop>
Simulation resumed(int threads, int resume_threads, Stop stop_here) {
    Simulation first(whole_run_config());
    first.set_threads(threads);
    bool sample_done = false;
    while (!stop_here(first, sample_done)) sample_done = first.advance();
    std::stringstream checkpoint;
    first.save(checkpoint);
    WholeRun second{Simulation(whole_run_config())};
    second.sim.load(checkpoint);
    second.sim.set_threads(resume_threads);
    finish(second);
    return second.sim;
}

}  // namespace

TEST(WholeRun, OneTwoAndThreeThreadsGiveTheSameBits) {
    const WholeRun& one = uninterrupted(1);
    ASSERT_GE(one.offset_wraps, 1) << "the run must wrap the Lees-Edwards offset";
    ASSERT_GE(one.sim.pair_list().rebuilds(), 3) << "the run must rebuild the pair list";
    ASSERT_GE(one.sim.samples().size(), 10u);
    // Rows are a subset of the candidate pairs: this many make the row build
    // of three threads run on a team (ContactSolver::set_min_pairs_per_thread).
    ASSERT_GE(one.sim.solver().rows().size(), 6000u);
    for (int threads : {2, 3}) {
        const WholeRun& other = uninterrupted(threads);
        EXPECT_TRUE(same_state(one.sim, other.sim)) << threads << " threads";
        EXPECT_EQ(one.offset_wraps, other.offset_wraps);
    }
}

TEST(WholeRun, CheckpointInThePreparationResumedOnOtherThreads) {
    const Simulation resumed_run = resumed(2, 3, [](const Simulation& s, bool) {
        return s.phase() == Simulation::Phase::Preparation && s.steps() == 150;
    });
    EXPECT_TRUE(same_state(uninterrupted(1).sim, resumed_run));
}

TEST(WholeRun, CheckpointInTheShearResumedOnOtherThreads) {
    // The driver checkpoints where a sample has just been completed.
    const Simulation resumed_run = resumed(3, 1, [](const Simulation& s, bool sample_done) {
        return sample_done && s.strain() > 0.3;
    });
    EXPECT_TRUE(same_state(uninterrupted(1).sim, resumed_run));
}
