#pragma once
// When the iteration over a step's contacts stops, and what it reports:
// the stopping rules, their settings, and the monitor that applies them
// sweep by sweep (ContactSolver::solve).
#include "granular/contact_residual.hpp"
#include "granular/row_blocks.hpp"

namespace granular {

// How the iteration decides that a step's contact problem is solved.
enum class StoppingRule {
    // Per-sweep relative change of the stress sums sum b_y R_y (sigma_yy and
    // the box force) and sum b_y R_x (sigma_xy) below `stress_tolerance`,
    // and no contact predicted to end the step overlapping by more than
    // `penetration_tolerance` (a length), or, if it started deeper, by more
    // than the overlap it is corrected to.
    Stress,
    // sum |dR| / sum |R| over one sweep below `impulse_tolerance` (the rule
    // of simulator versions <= 0.2).
    Impulse,
    // The velocity residual (contact_residual.hpp) at the current velocities:
    // its rms over the contacts below `velocity_tolerance` (a velocity),
    // measured every `residual_check_interval` sweeps.
    Velocity,
};

// A contact that started the step deeper than it is corrected to sits, once
// solved, exactly at its corrected overlap: the iteration only approaches that
// from either side, so the bound allows it this fraction of the tolerance
// above it (without it a tolerance below the deepest corrected overlap is
// never met, and every step runs to max_sweeps).
inline constexpr double kCorrectedOverlapSlack = 0.1;

struct StoppingCriterion {
    StoppingRule rule = StoppingRule::Stress;
    double stress_tolerance = 1e-3;
    double penetration_tolerance = 0.0;  // length; <= 0: not checked
    double impulse_tolerance = 1e-3;
    int max_sweeps = 500;
    // Non-smooth conjugate gradient over the Gauss–Seidel map (see solve()):
    // same fixed point, fewer sweeps on a dense packing.
    bool conjugate_gradient = false;
    double velocity_tolerance = 0.0;  // velocity rule: rms residual, a velocity
    int residual_check_interval = 10;  // velocity rule: sweeps between measurements
};

struct SolveStats {
    int sweeps = 0;
    double residual = 0.0;        // last sweep's sum|dR| / sum|R|
    double stress_change = 0.0;   // last sweep's max(|d S_yy|, |d S_xy|) / |S_yy|
    double max_penetration = 0.0; // last sweep's largest predicted overlap beyond the allowed one
                                  // (stress rule with an overlap bound only; else 0)
    bool converged = false;
    // Velocity rule: the residual at its last measurement (0 if none).
    double velocity_residual_rms = 0.0;
};

// Applies a StoppingCriterion to the sums of each sweep. The solver asks
// after each sweep whether a check on the final velocities is due (the
// stress rule's overlap bound), does it, and reports it back; the monitor
// keeps the statistics the solve returns.
class ConvergenceMonitor {
public:
    // stress_yy: sum b_y R_y of the warm start (the stress rule follows it).
    ConvergenceMonitor(const StoppingCriterion& stop, double stress_yy)
        : stop_(stop), stress_yy_(stress_yy) {}

    bool more_sweeps() const { return stats_.sweeps < stop_.max_sweeps && !stats_.converged; }
    int sweeps() const { return stats_.sweeps; }
    // The conjugate gradient moves the impulses, and with them the stress sum.
    void shift_stress(double d_syy) { stress_yy_ += d_syy; }
    // The sums of the sweep just finished: its measures and the decision.
    void end_sweep(const SweepSums& total);
    // Whether the overlaps must be checked on the final velocities before
    // stopping: those seen during a sweep were seen before its later rows
    // moved the grains once more.
    bool overlap_check_due() const {
        return stats_.converged && stop_.rule == StoppingRule::Stress &&
               stop_.penetration_tolerance > 0.0;
    }
    // The largest excess overlap on the final velocities.
    void overlap_checked(double worst);
    // Whether the velocity residual must be measured now (velocity rule:
    // every residual_check_interval sweeps, and at the cap, so that the
    // statistics carry the residual the step ends with).
    bool residual_check_due() const {
        return stop_.rule == StoppingRule::Velocity &&
               (stats_.sweeps % stop_.residual_check_interval == 0 ||
                stats_.sweeps >= stop_.max_sweeps);
    }
    void residual_checked(const ContactResidual& residual);
    const SolveStats& stats() const { return stats_; }

private:
    StoppingCriterion stop_;
    double stress_yy_;
    SolveStats stats_;
};

}  // namespace granular
