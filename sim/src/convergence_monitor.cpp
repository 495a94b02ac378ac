#include "granular/convergence_monitor.hpp"

#include <algorithm>
#include <cmath>

namespace granular {

void ConvergenceMonitor::end_sweep(const SweepSums& total) {
    SolveStats& s = stats_;
    ++s.sweeps;
    s.residual = total.abs_impulse > 0.0 ? total.abs_change / total.abs_impulse : 0.0;
    stress_yy_ += total.d_syy;
    const double change = std::max(std::abs(total.d_syy), std::abs(total.d_sxy));
    s.stress_change = change > 0.0 ? change / std::max(std::abs(stress_yy_), 1e-300) : 0.0;
    s.max_penetration = std::max(0.0, total.max_violation);
    if (stop_.rule == StoppingRule::Impulse) {
        s.converged = s.residual < stop_.impulse_tolerance;
    } else if (stop_.rule == StoppingRule::Velocity) {
        s.converged = false;  // decided by residual_checked()
    } else {
        s.converged = s.stress_change <= stop_.stress_tolerance &&
                      (stop_.penetration_tolerance <= 0.0 || s.max_penetration <= 0.0);
    }
}

void ConvergenceMonitor::residual_checked(const ContactResidual& residual) {
    stats_.velocity_residual_rms = residual.rms();
    stats_.converged = stats_.velocity_residual_rms <= stop_.velocity_tolerance;
}

void ConvergenceMonitor::overlap_checked(double worst) {
    stats_.max_penetration = std::max(0.0, worst);
    stats_.converged = worst <= 0.0;
}

}  // namespace granular
