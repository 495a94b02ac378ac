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
// once, and each core's wall seconds per unit strain are printed. Then a
// whole run on one and two threads (whole_run below), last the
// quasi-static targets (quasi_static_targets below).
#include "granular/config.hpp"
#include "granular/simulation.hpp"
#include "granular/thread_policy.hpp"

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <atomic>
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

// work() on one thread pinned to each of the first two processors, both at
// once: the two results, or false if a thread could not be pinned.
template <class Work>
bool side_by_side(Work work, double (&result)[2]) {
    if (std::thread::hardware_concurrency() < 2) return false;
    bool pinned[2] = {false, false};
    std::vector<std::thread> runs;
    for (int cpu = 0; cpu < 2; ++cpu)
        runs.emplace_back([&, cpu] {
            cpu_set_t set;
            CPU_ZERO(&set);
            CPU_SET(cpu, &set);
            pinned[cpu] = pthread_setaffinity_np(pthread_self(), sizeof(set), &set) == 0;
            result[cpu] = work();
        });
    for (std::thread& t : runs) t.join();
    return pinned[0] && pinned[1];
}

// Nanoseconds for one cache line to go from processor 0 to processor 1 and
// back (two pinned threads bouncing an atomic counter; the median of five
// measurements of 100000 round trips), or a negative number if the threads
// could not be pinned. The two threads of a solve meet at a barrier twice a
// sweep and share the grains at their strips' borders, so this latency, which
// the host sets by where it places the two virtual processors, bounds how
// well they can work together; two independent runs side by side do not see it.
double cache_line_round_trip_ns() {
    if (std::thread::hardware_concurrency() < 2) return -1.0;
    auto pin = [](int cpu) {
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(cpu, &set);
        return pthread_setaffinity_np(pthread_self(), sizeof(set), &set) == 0;
    };
    constexpr int kTrips = 100000;
    std::vector<double> trials;
    bool pinned = true;
    for (int trial = 0; trial < 5; ++trial) {
        alignas(64) std::atomic<int> flag{0};
        bool partner_pinned = false;  // written by the partner, read after join()
        std::thread partner([&] {
            partner_pinned = pin(1);
            for (int i = 0; i < kTrips; ++i) {
                while (flag.load(std::memory_order_acquire) != 2 * i + 1) {
                }
                flag.store(2 * i + 2, std::memory_order_release);
            }
        });
        pinned = pin(0) && pinned;
        const auto t0 = Clock::now();
        for (int i = 0; i < kTrips; ++i) {
            flag.store(2 * i + 1, std::memory_order_release);
            while (flag.load(std::memory_order_acquire) != 2 * i + 2) {
            }
        }
        trials.push_back(1e9 * std::chrono::duration<double>(Clock::now() - t0).count() / kTrips);
        partner.join();
        pinned = pinned && partner_pinned;
    }
    // Unpin this thread again (the runs after choose their own processors).
    cpu_set_t all;
    CPU_ZERO(&all);
    for (unsigned cpu = 0; cpu < std::thread::hardware_concurrency(); ++cpu) CPU_SET(cpu, &all);
    pthread_setaffinity_np(pthread_self(), sizeof(all), &all);
    if (!pinned) return -1.0;
    std::sort(trials.begin(), trials.end());
    return trials[trials.size() / 2];
}

// The default numerics on one thread, pinned to each of the first two
// processors, run side by side: wall seconds per unit strain of each.
std::string core_balance(const std::string& text, const Grains& grains, const ShearedCell& cell,
                        int warm_steps, int steps) {
    if (std::thread::hardware_concurrency() < 2) return "";
    double wall[2] = {0.0, 0.0};
    const bool pinned = side_by_side(
        [&] { return measure(text, {}, 1, grains, cell, warm_steps, steps).wall_per_strain; }, wall);
    if (!pinned) return "core balance: could not pin a thread to processors 0 and 1\n";
    const double slow = std::max(wall[0], wall[1]), fast = std::min(wall[0], wall[1]);
    char line[400];
    std::snprintf(line, sizeof line,
                  "core balance (N = %zu, default numerics, one thread pinned to each "
                  "processor, side by side): processor 0 %.2f, processor 1 %.2f wall s per "
                  "unit strain; the slower is %.0f %% slower\n",
                  grains.size(), wall[0], wall[1], 100.0 * (slow / fast - 1.0));
    return line;
}

// A whole run as a user starts it (preparation included, the default
// numerics): N = 2000, mu = 0.2, I = 5e-3, to a strain of `strain`, on one
// and on two threads, alternating (1, 2, 1, 2: the host drifts), and then
// on one thread pinned to each processor side by side: whether the two
// processors slow each other when both are busy, as T1 (1/T_p0 + 1/T_p1),
// their summed throughput in units of one thread's. It is not a bound on
// the two threads of one run: those share one working set where two runs
// have two (1.78x on two threads beside 1.40x side by side, 2026-12-22),
// but they pass cache lines to each other, which two runs never do; the
// round trip of a line between the processors, before and after, shows
// how dear that is at the time.
std::string whole_run(double strain) {
    const std::string text =
        "[grains]\ncount = 2000\nradius_min = 1.0\nradius_max = 1.3\nseed = 1\n"
        "[contact]\nfriction = 0.2\n[drive]\npressure = 1.0\ninertia = 5e-3\nstrain = " +
        std::to_string(strain) + "\ntransient = 0\n";
    // The wall time of the whole run; `preparation` gets that of its first
    // stage (the compression), where the contact network is still forming.
    auto run_once = [&](int threads, double* preparation = nullptr) {
        Simulation sim(parse_config(text, "benchmark", {"numerics.threads=" + std::to_string(threads)}));
        const auto t0 = Clock::now();
        while (sim.phase() == Simulation::Phase::Preparation) sim.advance();
        if (preparation) *preparation += std::chrono::duration<double>(Clock::now() - t0).count();
        while (sim.phase() != Simulation::Phase::Done) sim.advance();
        return std::chrono::duration<double>(Clock::now() - t0).count();
    };
    const double trip_before = cache_line_round_trip_ns();
    double one = 0.0, two = 0.0, one_preparation = 0.0, two_preparation = 0.0;
    for (int round = 0; round < 2; ++round) {
        std::fprintf(stderr, "bench: whole run, round %d ...\n", round + 1);
        one += run_once(1, &one_preparation) / 2.0;
        two += run_once(2, &two_preparation) / 2.0;
    }
    one_preparation /= 2.0;
    two_preparation /= 2.0;
    double side[2] = {0.0, 0.0};
    const bool pinned = side_by_side([&] { return run_once(1); }, side);
    const double trip_after = cache_line_round_trip_ns();
    char line[1000];
    const double speedup = one / two;
    int at = std::snprintf(line, sizeof line,
                           "whole run (N = 2000, mu = 0.2, I = 5e-3, preparation and a strain of "
                           "%.2g, default numerics): 1 thread %.2f s, 2 threads %.2f s (mean of "
                           "two, alternating): %.2fx (target >= 1.5x: %s); of which the "
                           "preparation %.2f s and %.2f s (%.2fx), the shear %.2f s and %.2f s "
                           "(%.2fx)",
                           strain, one, two, speedup, speedup >= 1.5 ? "met" : "not met",
                           one_preparation, two_preparation, one_preparation / two_preparation,
                           one - one_preparation, two - two_preparation,
                           (one - one_preparation) / (two - two_preparation));
    if (pinned)
        at += std::snprintf(line + at, sizeof line - at,
                            "; two independent runs, one thread on each processor side by "
                            "side: %.2f s and %.2f s, together %.2fx one thread's throughput",
                            side[0], side[1], one * (1.0 / side[0] + 1.0 / side[1]));
    if (trip_before > 0.0 && trip_after > 0.0)
        std::snprintf(line + at, sizeof line - at,
                      "; a cache line from processor 0 to 1 and back: %.0f ns before, %.0f ns "
                      "after\n",
                      trip_before, trip_after);
    else
        std::snprintf(line + at, sizeof line - at, "\n");
    return line;
}

}  // namespace

int run(int argc, char** argv);

// The quasi-static solve (docs/notebook/2026-12-22.md, "The quasi-static solve"): at the
// paper's I = 5e-4, one thread, each case prepared, sheared to a strain of
// 0.05 with the default numerics and measured over the next `steps` steps:
// the share of steps stopped by max_sweeps, the sweeps per step, and the
// median over the steps of the velocity residual's rms (units of
// gamma_dot d), against the targets of the quasi-static issue. The strain
// is short of the steady state: the numbers show where the solve stands,
// they are not the steady-state values. The residual is read off the
// histogram of summary.json (upper edges of bins 10^0.25 wide).
struct QuasiStaticCase {
    const char* label;
    std::string config;
    double max_capped_share;  // target (fraction of the shear steps); < 0: none
    double max_sweeps_per_step;
};

std::string quasi_static_targets(int steps) {
    auto text = [](int n, double r_max, double mu) {
        return "[grains]\ncount = " + std::to_string(n) +
               "\nradius_min = 1.0\nradius_max = " + std::to_string(r_max) +
               "\nseed = 5\n[contact]\nfriction = " + std::to_string(mu) +
               "\n[drive]\npressure = 1.0\ninertia = 5e-4\nstrain = 1000\ntransient = 0\n"
               "[numerics]\npreparation_time = 40\n[output]\nlayers = " +
               std::to_string(std::clamp(n / 8, 1, 40)) + "\n";
    };
    const std::vector<QuasiStaticCase> cases = {
        {"N = 500 equal, mu = 0.5", text(500, 1.0, 0.5), 0.01, 150},
        {"N = 1000 poly, mu = 0.1", text(1000, 1.3, 0.1), -1, 80},
        {"N = 1000 poly, mu = 0.2", text(1000, 1.3, 0.2), -1, 80},
    };
    std::string out =
        "Quasi-static solve, I = 5e-4, one thread (after a strain of 0.05; not steady):\n\n"
        "| case | steps | capped | target | sweeps/step | target | median rms residual "
        "(gamma_dot d) | met |\n|---|---|---|---|---|---|---|---|\n";
    for (const QuasiStaticCase& c : cases) {
        std::fprintf(stderr, "bench: quasi-static, %s ...\n", c.label);
        Simulation sim(parse_config(c.config, "benchmark"));
        sim.set_threads(1);
        while (sim.phase() == Simulation::Phase::Preparation) sim.advance();
        while (sim.strain() < 0.05) sim.advance();
        const long long capped0 = sim.capped_shear_steps(), shear0 = sim.shear_steps();
        const long long steps0 = sim.steps();
        const double sweeps0 = sim.total_sweeps();
        const ResidualHistogram before = sim.residual_histogram();
        while (sim.shear_steps() - shear0 < steps) sim.advance();
        ResidualHistogram measured = sim.residual_histogram();
        for (int b = 0; b < ResidualHistogram::kBins; ++b) measured.rms[b] -= before.rms[b];
        const double capped =
            static_cast<double>(sim.capped_shear_steps() - capped0) / static_cast<double>(steps);
        const double sweeps = (sim.total_sweeps() - sweeps0) / static_cast<double>(sim.steps() - steps0);
        const bool met = (c.max_capped_share < 0.0 || capped <= c.max_capped_share) &&
                         sweeps <= c.max_sweeps_per_step;
        char target[32] = "-";
        if (c.max_capped_share >= 0.0)
            std::snprintf(target, sizeof target, "<= %.0f %%", 100.0 * c.max_capped_share);
        char line[400];
        std::snprintf(line, sizeof line, "| %s | %d | %.1f %% | %s | %.0f | <= %.0f | <= %.2g | %s |\n",
                      c.label, steps, 100.0 * capped, target, sweeps, c.max_sweeps_per_step,
                      ResidualHistogram::quantile(measured.rms, 0.5), met ? "yes" : "no");
        out += line;
    }
    return out;
}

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

    // GRANULAR_BENCH_WHOLE_RUN=only runs the whole run alone (a minute),
    // GRANULAR_BENCH_QUASI_STATIC=only the quasi-static targets alone.
    const char* whole_env = std::getenv("GRANULAR_BENCH_WHOLE_RUN");
    if (whole_env && std::string(whole_env) == "only") {
        std::printf("%s", whole_run(0.5).c_str());
        return 0;
    }
    const char* quasi_env = std::getenv("GRANULAR_BENCH_QUASI_STATIC");
    const char* qs_steps = std::getenv("GRANULAR_BENCH_QUASI_STATIC_STEPS");
    const int quasi_static_steps = qs_steps ? std::atoi(qs_steps) : 400;
    if (quasi_env && std::string(quasi_env) == "only") {
        std::printf("%s", quasi_static_targets(quasi_static_steps).c_str());
        return 0;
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
    // GRANULAR_BENCH_WHOLE_RUN=0 leaves the whole run out.
    if (!whole_env || std::string(whole_env) != "0") std::printf("\n%s", whole_run(0.5).c_str());
    // GRANULAR_BENCH_QUASI_STATIC=0 leaves the quasi-static section out.
    if (!quasi_env || std::string(quasi_env) != "0")
        std::printf("\n%s", quasi_static_targets(quasi_static_steps).c_str());
    return 0;
}
