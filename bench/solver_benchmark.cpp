// `make bench`: throughput of the contact-dynamics engine on dense sheared
// polydisperse packings (mu = 0.2, I = 5e-3, radii U[1.0, 1.3]).
//
// For each N (default 1000 and 5000) one packing is prepared and sheared a
// little; every variant then starts from that same state, runs a few steps to
// establish its warm start, and is timed over the next steps:
//   - "new": the default numerics;
//   - "old": the numerics of simulator 0.2 selected by config keys on this
//     binary (impulse stopping rule at 1e-3, dt = 0.05 t0, no Verlet skin,
//     plain Gauss–Seidel);
//   - "0.3": the numerics of simulator 0.3 (stress rule, plain sweeps);
// each with 1 and 2 threads. Printed per variant: contact updates per second
// inside the sweep (rows x sweeps / solver wall time), per core, and per
// second of processor time (which a loaded machine disturbs less), sweeps
// per step, rows per step, the share of rows in vector blocks of fewer than
// eight rows (row_blocks.hpp), wall seconds per unit strain, and the ratio of the
// old variant's wall time per unit strain to each variant's at the same
// thread count, all measured in this one run (the machine is shared: compare
// ratios). GRANULAR_BENCH_CANDIDATE adds a variant of one's own.
//
// Two threads can go no faster than their slower core allows (each sweeps
// its own strips between barriers), and on a shared host one core may be
// slower than the other for minutes at a time. After the table, the
// default numerics run on one thread pinned to each processor, both at
// once, and each core's wall seconds per unit strain are printed.
#include "granular/config.hpp"
#include "granular/simulation.hpp"
#include "granular/thread_policy.hpp"

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <thread>
#include <vector>

using namespace granular;
using Clock = std::chrono::steady_clock;

namespace {

std::string base_config(int n) {
    return "[grains]\ncount = " + std::to_string(n) +
           "\nradius_min = 1.0\nradius_max = 1.3\nseed = 1\n[contact]\nfriction = 0.2\n"
           "[drive]\npressure = 1.0\ninertia = 5e-3\nstrain = 1000\ntransient = 0\n"
           // The config's default of 40 layers needs 320 grains (one layer per 8).
           "[output]\nlayers = " +
           std::to_string(std::clamp(n / 8, 1, 40)) + "\n";
}

// The numerics of simulator 0.2, as overrides of this binary's keys.
// (0.2 had a fixed tolerance and a cap of 500 sweeps.)
const std::vector<std::string> kOldNumerics = {
    "numerics.stopping_rule=\"impulse\"", "numerics.tolerance=1e-3",
    "numerics.tolerance_strain_step=0", "numerics.max_sweeps=500", "numerics.dt_scale=0.05",
    "numerics.skin=0", "numerics.acceleration=\"none\""};
// Simulator 0.3: the stress rule (overlap bound 5e-4 d) with plain sweeps.
const std::vector<std::string> kNumerics03 = {"numerics.stopping_rule=\"stress\"",
                                                    "numerics.acceleration=\"none\""};

struct Measurement {
    double updates_per_second = 0, updates_per_cpu_second = 0, sweeps_per_step = 0;
    double rows_per_step = 0;
    double partial_block_share = 0;  // rows in vector blocks of fewer than 4 rows
    double wall_per_strain = 0, rebuilds_per_step = 0;
    int strips = 0;  // of the last step (sweep_schedule.hpp)
};

Measurement measure(const std::string& text, std::vector<std::string> overrides, int threads,
                    const Grains& grains, const ShearedCell& cell, int warm_steps,
                    int steps) {
    overrides.push_back("numerics.preparation_time=0");
    overrides.push_back("numerics.threads=" + std::to_string(threads));
    const Config cfg = parse_config(text, "benchmark", overrides);
    Simulation sim(cfg, grains, cell);
    for (int s = 0; s < warm_steps; ++s) sim.advance();
    const double solve0 = sim.solve_seconds, cpu0 = sim.solve_cpu_seconds;
    const long long updates0 = sim.contact_updates;
    const double sweeps0 = sim.total_sweeps();
    const long long rebuilds0 = sim.pair_list().rebuilds();
    double rows = 0.0, partial = 0.0;
    const auto t0 = Clock::now();
    for (int s = 0; s < steps; ++s) {
        sim.advance();
        rows += static_cast<double>(sim.solver().rows().size());
        partial += sim.solver().row_blocks().rows_in_partial_blocks();
    }
    const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
    Measurement m;
    const double updates = static_cast<double>(sim.contact_updates - updates0);
    m.updates_per_second = updates / (sim.solve_seconds - solve0);
    m.updates_per_cpu_second = updates / (sim.solve_cpu_seconds - cpu0);
    m.sweeps_per_step = (sim.total_sweeps() - sweeps0) / steps;
    m.rows_per_step = rows / steps;
    m.partial_block_share = sim.solver().vector_sweep() ? partial / rows : 0.0;
    m.rebuilds_per_step = static_cast<double>(sim.pair_list().rebuilds() - rebuilds0) / steps;
    m.strips = sim.solver().schedule().strips;
    const double steps_per_strain = 1.0 / (cfg.shear_rate() * cfg.time_step());
    m.wall_per_strain = wall / steps * steps_per_strain;
    return m;
}

// The default numerics on one thread, pinned to each of the first two
// processors, run side by side: wall seconds per unit strain of each.
std::string core_balance(const std::string& text, const Grains& grains, const ShearedCell& cell,
                        int warm_steps, int steps) {
    if (std::thread::hardware_concurrency() < 2) return "";
    double wall[2] = {0.0, 0.0};
    bool pinned[2] = {false, false};
    std::vector<std::thread> runs;
    for (int cpu = 0; cpu < 2; ++cpu)
        runs.emplace_back([&, cpu] {
            cpu_set_t set;
            CPU_ZERO(&set);
            CPU_SET(cpu, &set);
            pinned[cpu] = pthread_setaffinity_np(pthread_self(), sizeof(set), &set) == 0;
            wall[cpu] = measure(text, {}, 1, grains, cell, warm_steps, steps).wall_per_strain;
        });
    for (std::thread& t : runs) t.join();
    if (!pinned[0] || !pinned[1]) return "core balance: could not pin a thread to processors 0 and 1\n";
    const double slow = std::max(wall[0], wall[1]), fast = std::min(wall[0], wall[1]);
    char line[400];
    std::snprintf(line, sizeof line,
                  "core balance (N = %zu, default numerics, one thread pinned to each "
                  "processor, side by side): processor 0 %.2f, processor 1 %.2f wall s per "
                  "unit strain; the slower is %.0f %% slower\n",
                  grains.size(), wall[0], wall[1], 100.0 * (slow / fast - 1.0));
    return line;
}

}  // namespace

int run(int argc, char** argv);

int main(int argc, char** argv) {
    granular::reexec_with_spinning_threads(argv);  // the 2-thread variants
    try {
        return run(argc, argv);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "granular-bench: %s\n", e.what());
        return 2;
    }
}

int run(int argc, char** argv) {
    std::vector<int> sizes;
    for (int a = 1; a < argc; ++a) {
        char* end = nullptr;
        const long n = std::strtol(argv[a], &end, 10);
        if (end == argv[a] || *end != '\0' || n < 2 || n > 1000000) {
            std::fprintf(stderr,
                         "usage: granular-bench [GRAINS ...]  (default: 1000 5000; env "
                         "GRANULAR_BENCH_STEPS, GRANULAR_BENCH_CANDIDATE)\n"
                         "granular-bench: '%s' is not a grain count in [2, 1000000]\n",
                         argv[a]);
            return 2;
        }
        sizes.push_back(static_cast<int>(n));
    }
    if (sizes.empty()) sizes = {1000, 5000};
    const char* steps_env = std::getenv("GRANULAR_BENCH_STEPS");
    const int steps = steps_env ? std::atoi(steps_env) : 100;
    const int warm_steps = 10;
    // One more variant to compare, as ';'-separated config overrides, e.g.
    // GRANULAR_BENCH_CANDIDATE='numerics.stress_tolerance=1e-4'.
    std::vector<std::string> candidate_overrides;
    std::string candidate_label;
    if (const char* env = std::getenv("GRANULAR_BENCH_CANDIDATE")) {
        candidate_label = env;
        std::string rest = env;
        for (std::size_t at; (at = rest.find(';')) != std::string::npos; rest.erase(0, at + 1))
            if (at > 0) candidate_overrides.push_back(rest.substr(0, at));
        if (!rest.empty()) candidate_overrides.push_back(rest);
    }

    std::string balance;  // printed after the table
    std::printf("| N | numerics | threads | updates/s | updates/s per core | updates per "
                "CPU s | sweeps/step | rows/step | strips | rows in partial blocks | list rebuilds/step | "
                "wall s per unit strain | old / this |\n"
                "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (int n : sizes) {
        const std::string text = base_config(n);
        Simulation prep(parse_config(text, "benchmark", {"numerics.preparation_time=40"}));
        std::fprintf(stderr, "bench: preparing N = %d ...\n", n);
        while (prep.phase() == Simulation::Phase::Preparation) prep.advance();
        // Shear a little so that the contact network is a sheared one.
        const double warmup_strain = 0.1;
        std::fprintf(stderr, "bench: shearing to strain %.2f ...\n", warmup_strain);
        while (prep.strain() < warmup_strain) prep.advance();
        const Grains& grains = prep.grains();
        const ShearedCell& cell = prep.cell();
        for (int threads : {1, 2}) {
            std::fprintf(stderr, "bench: N = %d, %d thread(s) ...\n", n, threads);
            const Measurement fresh = measure(text, {}, threads, grains, cell, warm_steps, steps);
            const Measurement v03 =
                measure(text, kNumerics03, threads, grains, cell, warm_steps, steps);
            const Measurement old =
                measure(text, kOldNumerics, threads, grains, cell, warm_steps, steps);
            std::vector<const Measurement*> rows = {&fresh, &v03, &old};
            std::vector<std::string> names = {"new (defaults)", "0.3 (stress rule, plain)",
                                              "old (0.2)"};
            Measurement candidate;
            if (!candidate_overrides.empty()) {
                candidate = measure(text, candidate_overrides, threads, grains, cell, warm_steps,
                                    steps);
                rows.push_back(&candidate);
                names.push_back(candidate_label);
            }
            for (std::size_t k = 0; k < rows.size(); ++k) {
                const Measurement& m = *rows[k];
                std::printf("| %d | %s | %d | %.3g | %.3g | %.3g | %.1f | %.0f | %d | %.1f %% | "
                            "%.3f | %.2f | ",
                            n, names[k].c_str(), threads, m.updates_per_second,
                            m.updates_per_second / threads, m.updates_per_cpu_second,
                            m.sweeps_per_step, m.rows_per_step, m.strips,
                            100.0 * m.partial_block_share,
                            m.rebuilds_per_step, m.wall_per_strain);
                if (rows[k] == &old) std::printf("1 |\n");
                else std::printf("%.2f |\n", old.wall_per_strain / m.wall_per_strain);
            }
            std::fflush(stdout);
        }
        if (n == sizes.front()) {
            std::fprintf(stderr, "bench: N = %d, one thread on each processor ...\n", n);
            balance = core_balance(text, grains, cell, warm_steps, steps);
        }
    }
    if (!balance.empty()) std::printf("\n%s", balance.c_str());
    return 0;
}
