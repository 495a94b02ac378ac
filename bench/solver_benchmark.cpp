// `make bench`: throughput of the contact-dynamics engine on a dense sheared
// polydisperse packing (N = 2000, mu = 0.2, I = 5e-3 by default).
//
// Prints: Gauss–Seidel contact updates per second (rows x sweeps / solver
// seconds), steps per second, wall seconds per unit strain, mean sweeps per
// step and the share of time in neighbour search, solver and the rest; and a
// kernel-only figure (fixed sweeps on a frozen configuration), which isolates
// the sweep from the convergence behaviour.
#include "granular/config.hpp"
#include "granular/simulation.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

using namespace granular;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
    const int n = argc > 1 ? std::atoi(argv[1]) : 2000;
    const int measure_steps = argc > 2 ? std::atoi(argv[2]) : 200;
    const std::string text =
        "[grains]\ncount = " + std::to_string(n) +
        "\nradius_min = 1.0\nradius_max = 1.3\nseed = 1\n[contact]\nfriction = 0.2\n"
        "[drive]\npressure = 1.0\ninertia = 5e-3\nstrain = 1000\n"
        "[numerics]\npreparation_time = 40\n";
    const Config cfg = parse_config(text, "benchmark");
    Simulation sim(cfg);
    std::fprintf(stderr, "bench: preparing N = %d ...\n", n);
    while (sim.phase() == Simulation::Phase::Preparation) sim.advance();
    // Shear a little so that the contact network is a sheared one.
    const double warmup_strain = 0.15;
    std::fprintf(stderr, "bench: shearing to strain %.2f ...\n", warmup_strain);
    while (sim.strain() < warmup_strain) sim.advance();

    const double search0 = sim.search_seconds, solve0 = sim.solve_seconds;
    const long long updates0 = sim.contact_updates;
    const double sweeps0 = sim.total_sweeps();
    const long long steps0 = sim.steps();
    double rows = 0.0;
    const auto t0 = Clock::now();
    for (int s = 0; s < measure_steps; ++s) {
        sim.advance();
        rows += static_cast<double>(sim.solver().rows().size());
    }
    const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
    const double search = sim.search_seconds - search0, solve = sim.solve_seconds - solve0;
    const double steps = static_cast<double>(sim.steps() - steps0);
    const double updates = static_cast<double>(sim.contact_updates - updates0);
    const double steps_per_strain = 1.0 / (cfg.shear_rate() * cfg.time_step());

    // Kernel only: the same configuration with a fixed number of sweeps
    // (a tolerance no sweep can meet), timed on its second step so that the
    // warm start is in place.
    const int kernel_sweeps = 200;
    const Config fixed = parse_config(text + "tolerance = 1e-300\nmax_sweeps = " +
                                          std::to_string(kernel_sweeps) + "\n",
                                      "benchmark");
    Simulation kernel(fixed, sim.grains(), sim.cell());
    const StepControl shear;
    kernel.step(shear);
    const double k_solve0 = kernel.solve_seconds;
    const long long k_updates0 = kernel.contact_updates;
    kernel.step(shear);
    const double k_rate = static_cast<double>(kernel.contact_updates - k_updates0) /
                          (kernel.solve_seconds - k_solve0);

    std::printf("| quantity | value |\n|---|---|\n");
    std::printf("| grains | %d |\n", n);
    std::printf("| contact rows per step (incl. near contacts) | %.0f |\n", rows / measure_steps);
    std::printf("| mean sweeps per step | %.1f |\n", (sim.total_sweeps() - sweeps0) / steps);
    std::printf("| contact updates per second (solver) | %.3g |\n", updates / solve);
    std::printf("| contact updates per second (kernel, %d fixed sweeps) | %.3g |\n",
                kernel_sweeps, k_rate);
    std::printf("| steps per second | %.2f |\n", steps / wall);
    std::printf("| wall seconds per unit strain (I = 5e-3, dt = %.4g) | %.0f |\n",
                cfg.time_step(), steps_per_strain / (steps / wall));
    std::printf("| time share: neighbour search + contact rows | %.1f %% |\n", 100 * search / wall);
    std::printf("| time share: Gauss-Seidel solver | %.1f %% |\n", 100 * solve / wall);
    std::printf("| time share: rest (integration, drift, stress, profiles) | %.1f %% |\n",
                100 * (wall - search - solve) / wall);
    return 0;
}
