// What one step of a solver built on a direct factorisation would cost,
// in units of the Gauss-Seidel sweep it would replace.
//
// A semi-smooth Newton step or an ADMM iteration on the contact problem
// solves, at its core, a linear system in the grains' velocities with the
// matrix A = M + rho J^T J (M: the grains' masses and moments of inertia;
// J: the relative velocity of each active contact, three rows a contact).
// This program prepares a packing, shears it to a strain of 0.05 at
// I = 5e-4 with the default numerics (the state `granular-stall-trace`
// traces), assembles A from the active contacts, and times its sparse
// Cholesky factorisation (Eigen's SimplicialLLT with its AMD ordering) and
// one solve with the factor, against one sweep of the rows at the engine's
// measured rate (`make bench`). Arguments (key=value): grains (500),
// radius_max (1.0; radius_min is 1), friction (0.5).
// (docs/notebook/2026-12-22.md, "What a direct solve of the network costs")
#include "granular/config.hpp"
#include "granular/simulation.hpp"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

using namespace granular;
using Clock = std::chrono::steady_clock;

namespace {

// Seconds per row update of a sweep on one core (`make bench`, N = 1000:
// 1.48-1.52e8 updates per second; docs/notebook/2026-12-22.md, "`make bench`
// before and after the engine changes of 2026-12-22").
constexpr double kSecondsPerRowUpdate = 1.0 / 1.5e8;

double seconds_since(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

// J: for each contact with a non-zero impulse, the three rows of
// u = v_i - v_j + r_i n x w_i + r_j n x w_j (the affine parts of u are
// constants and do not enter the matrix).
Eigen::SparseMatrix<double> contact_jacobian(const Simulation& sim, int& active) {
    const Grains& g = sim.grains();
    std::vector<Eigen::Triplet<double>> entries;
    active = 0;
    for (const ContactRow& c : sim.solver().rows()) {
        if (c.impulse.isZero(0.0)) continue;
        const int row = 3 * active++;
        const Vec3& n = c.normal;
        // [n]x, the matrix of w -> n x w.
        const double cross[3][3] = {
            {0.0, -n.z(), n.y()}, {n.z(), 0.0, -n.x()}, {-n.y(), n.x(), 0.0}};
        for (int a = 0; a < 3; ++a) {
            entries.emplace_back(row + a, 6 * c.i + a, 1.0);
            entries.emplace_back(row + a, 6 * c.j + a, -1.0);
            for (int b = 0; b < 3; ++b) {
                if (cross[a][b] == 0.0) continue;
                entries.emplace_back(row + a, 6 * c.i + 3 + b, g.radius[c.i] * cross[a][b]);
                entries.emplace_back(row + a, 6 * c.j + 3 + b, g.radius[c.j] * cross[a][b]);
            }
        }
    }
    Eigen::SparseMatrix<double> J(3 * active, 6 * static_cast<int>(g.size()));
    J.setFromTriplets(entries.begin(), entries.end());
    return J;
}

Eigen::SparseMatrix<double> mass_matrix(const Grains& g) {
    std::vector<Eigen::Triplet<double>> entries;
    for (std::size_t i = 0; i < g.size(); ++i)
        for (int a = 0; a < 3; ++a) {
            entries.emplace_back(6 * i + a, 6 * i + a, 1.0 / g.inv_mass[i]);
            entries.emplace_back(6 * i + 3 + a, 6 * i + 3 + a, 1.0 / g.inv_inertia[i]);
        }
    const int dof = 6 * static_cast<int>(g.size());
    Eigen::SparseMatrix<double> M(dof, dof);
    M.setFromTriplets(entries.begin(), entries.end());
    return M;
}

}  // namespace

int main(int argc, char** argv) {
    int grains = 500;
    double radius_max = 1.0, friction = 0.5;
    for (int a = 1; a < argc; ++a) {
        const std::string arg = argv[a];
        const auto eq = arg.find('=');
        const std::string key = arg.substr(0, eq), value = eq == std::string::npos ? "" : arg.substr(eq + 1);
        char* end = nullptr;
        const double x = std::strtod(value.c_str(), &end);
        if (eq == std::string::npos || end == value.c_str() || *end != '\0') {
            std::fprintf(stderr, "granular-factorisation-cost: '%s' is not key=number\n", argv[a]);
            return 2;
        }
        if (key == "grains" && x >= 16 && x <= 20000) grains = static_cast<int>(x);
        else if (key == "radius_max" && x >= 1.0 && x <= 3.0) radius_max = x;
        else if (key == "friction" && x >= 0.0 && x <= 2.0) friction = x;
        else {
            std::fprintf(stderr,
                         "granular-factorisation-cost: '%s': keys are grains (16-20000), "
                         "radius_max (1-3), friction (0-2)\n",
                         argv[a]);
            return 2;
        }
    }
    const std::string text =
        "[grains]\ncount = " + std::to_string(grains) + "\nradius_min = 1.0\nradius_max = " +
        std::to_string(radius_max) + "\nseed = 5\n[contact]\nfriction = " +
        std::to_string(friction) +
        "\n[drive]\npressure = 1.0\ninertia = 5e-4\nstrain = 1\ntransient = 0\n[output]\nlayers = " +
        std::to_string(std::clamp(grains / 8, 1, 40)) + "\n";
    Simulation sim(parse_config(text, "factorisation-cost", {"numerics.preparation_time=40"}));
    std::fprintf(stderr, "granular-factorisation-cost: preparing and shearing to 0.05 ...\n");
    while (sim.phase() == Simulation::Phase::Preparation) sim.advance();
    while (sim.strain() < 0.05) sim.advance();

    int active = 0;
    const Eigen::SparseMatrix<double> J = contact_jacobian(sim, active);
    const Eigen::SparseMatrix<double> M = mass_matrix(sim.grains());
    // rho: one grain's mass, so that both terms are of one size.
    const double rho = 1.0 / sim.grains().inv_mass[0];
    const Eigen::SparseMatrix<double> JtJ = J.transpose() * J;
    const Eigen::SparseMatrix<double> A = M + rho * JtJ;

    Eigen::SimplicialLLT<Eigen::SparseMatrix<double>> factor;
    auto t0 = Clock::now();
    factor.analyzePattern(A);
    const double ordering = seconds_since(t0);
    constexpr int kFactorisations = 5, kSolves = 20;
    t0 = Clock::now();
    for (int r = 0; r < kFactorisations; ++r) factor.factorize(A);
    const double factorisation = seconds_since(t0) / kFactorisations;
    if (factor.info() != Eigen::Success) {
        std::fprintf(stderr, "granular-factorisation-cost: the factorisation failed\n");
        return 1;
    }
    const Eigen::VectorXd rhs = Eigen::VectorXd::Ones(A.rows());
    Eigen::VectorXd x;
    t0 = Clock::now();
    for (int r = 0; r < kSolves; ++r) x = factor.solve(rhs);
    const double solve = seconds_since(t0) / kSolves;

    const std::size_t rows = sim.solver().rows().size();
    const double sweep = kSecondsPerRowUpdate * static_cast<double>(rows);
    const long long factor_entries = factor.matrixL().nestedExpression().nonZeros();
    std::printf(
        "N = %d, radii [1, %.2g], mu = %.2g, I = 5e-4 at strain 0.05: %zu rows, %d active "
        "contacts, %ld unknowns, %lld entries in A, %lld in its factor\n"
        "ordering %.1f ms; factorisation %.1f ms = %.0f sweeps; one solve with the factor "
        "%.2f ms = %.0f sweeps (a sweep of these rows: %.1f us at 1.5e8 row updates per second)\n",
        grains, radius_max, friction, rows, active, static_cast<long>(A.rows()),
        static_cast<long long>(A.nonZeros()), factor_entries, 1e3 * ordering, 1e3 * factorisation,
        factorisation / sweep, 1e3 * solve, solve / sweep, 1e6 * sweep);
    return 0;
}
