#pragma once
// The Moreau–Jean time stepper of the sheared cell, and the bookkeeping of a
// run: preparation, shear, samples, steady-state averages.
#include "granular/config.hpp"
#include "granular/contact_solver.hpp"
#include "granular/grains.hpp"
#include "granular/neighbor_search.hpp"
#include "granular/observables.hpp"
#include "granular/sheared_cell.hpp"
#include "granular/verlet_list.hpp"

#include <optional>
#include <string>
#include <vector>

namespace granular {

// The contact friction field a config describes.
FrictionField friction_field(const Config& config);

// Per-step record of what the step did.
struct StepReport {
    Mat3 stress = Mat3::Zero();
    int sweeps = 0;
    double residual = 0.0;
    bool capped = false;  // the iteration stopped at max_sweeps
    // The velocity-space residual at the step's final velocities
    // (contact_residual.hpp), in units of gamma_dot d (d the mean diameter).
    double velocity_residual_rms = 0.0, velocity_residual_max = 0.0;
    int candidates = 0;
    int contacts = 0;
    double max_overlap = 0.0;
    double search_seconds = 0.0, solve_seconds = 0.0, other_seconds = 0.0;
};

// Options of one step that are not part of the physical state.
struct StepControl {
    bool shear = true;            // Lees–Edwards driving on
    bool barostat = true;         // Ly moves
    double max_dilation_rate = 0.0;  // |dLy/dt|/Ly cap (0: none); used while preparing
    bool measure_stress = true;
};

// One averaging sample (a stretch of sample_strain).
struct Sample {
    double t = 0, gamma = 0, Ly = 0, phi = 0;
    Mat3 stress = Mat3::Zero();
    double inertia = 0;
    int contacts = 0;
    double sweeps = 0, residual = 0, max_overlap = 0;
    // Velocity residual in units of gamma_dot d: the rms over the sample's
    // steps and contacts, and the largest of any contact in the sample.
    double velocity_residual_rms = 0, velocity_residual_max = 0;
};

class Simulation {
public:
    explicit Simulation(const Config& config);
    // For tests: a given set of grains in a given cell.
    Simulation(const Config& config, Grains grains, ShearedCell cell);

    StepReport step(const StepControl& control);

    // --- run bookkeeping used by the driver ---
    enum class Phase { Preparation, Shear, Done };
    // Advances by one step in the current phase, accumulating samples and
    // profiles; returns true when a sample was completed.
    bool advance();
    Phase phase() const { return phase_; }
    double strain() const { return strain_; }
    double time() const { return time_; }
    const Sample& last_sample() const { return samples_.back(); }
    const std::vector<Sample>& samples() const { return samples_; }
    const LayerProfile& profile() const { return profile_; }

    const Config& config() const { return config_; }
    const Grains& grains() const { return grains_; }
    const ShearedCell& cell() const { return cell_; }
    double dt() const { return dt_; }
    double solid_fraction() const { return grains_.solid_volume() / cell_.volume(); }
    double max_overlap_seen() const { return max_overlap_seen_; }
    double total_sweeps() const { return total_sweeps_; }
    // Steps whose Gauss–Seidel iteration stopped at max_sweeps before its
    // stopping rule held (summary.json).
    long long unconverged_steps() const { return unconverged_steps_; }
    // The same for the shear steps alone (the preparation apart), and their count.
    long long capped_shear_steps() const { return capped_shear_steps_; }
    long long shear_steps() const { return shear_steps_; }
    const ResidualHistogram& residual_histogram() const { return residual_histogram_; }
    // Per-row velocity residuals of the last step (indexed like
    // solver().rows(), units of gamma_dot d), when asked for (diagnostics).
    void record_row_residuals(bool on) { record_row_residuals_ = on; }
    const std::vector<double>& row_residuals() const { return row_residuals_; }
    // Velocity scale of the residual: gamma_dot times the mean diameter.
    double residual_velocity_scale() const;
    long long steps() const { return steps_; }
    const ContactSolver& solver() const { return solver_; }
    // Impulses carried to the next step, labelled for the geometry after this
    // step's wraps (what the next build matches against).
    const std::vector<WarmStartEntry>& warm_start() const { return warm_; }
    const VerletList& pair_list() const { return verlet_; }
    // Gap below which the last step made a contact row (its margin).
    double last_gap_cutoff() const { return last_gap_cutoff_; }
    void set_threads(int threads) {
        solver_.set_threads(threads);
        verlet_.set_threads(threads);
    }
    // For convergence studies: solve the next steps with another stopping
    // criterion than the config's (the state, dt and warm start are kept).
    void set_stopping_criterion(const StoppingCriterion& stop) { stopping_override_ = stop; }
    StoppingCriterion stopping_criterion() const;
    // For convergence studies: another order of the rows within a strip.
    void set_sweep_order(SweepOrder order) { solver_.set_sweep_order(order); }

    // Timing totals (seconds) of the parts of a step.
    double search_seconds = 0.0, solve_seconds = 0.0, other_seconds = 0.0;
    long long contact_updates = 0;  // rows x sweeps
    // Processor time of the solver, summed over its threads (not in
    // checkpoints: a diagnostic of the current process only).
    double solve_cpu_seconds = 0.0;

    // Checkpoint state (binary, same build).
    void save(std::ostream& out) const;
    void load(std::istream& in);

private:
    // Ends the run with a one-line error (std::runtime_error) naming the
    // step when `finite` is false: a blown-up state must fail, not hang.
    void require_finite_state(bool finite, const char* what) const;
    // Every coordinate, velocity and spin finite (at construction and load).
    static bool all_finite(const Grains& grains);
    void finish_sample();
    double margin() const;
    void number_grains_by_height();

    Config config_;
    Grains grains_;
    ShearedCell cell_;
    std::optional<StoppingCriterion> stopping_override_;
    VerletList verlet_;
    ContactSolver solver_;
    FrictionField friction_;
    BarostatState barostat_;
    std::vector<WarmStartEntry> warm_;
    std::vector<int> memory_order_;  // grain k is grain memory_order_[k] of the initial state
    double dt_ = 0.0;
    double last_gap_cutoff_ = 0.0;
    double shear_rate_ = 0.0;
    double solid_volume_ = 0.0;

    Phase phase_ = Phase::Preparation;
    long long steps_ = 0;
    double time_ = 0.0, prep_time_ = 0.0, strain_ = 0.0;
    double max_overlap_seen_ = 0.0, total_sweeps_ = 0.0;
    long long unconverged_steps_ = 0;
    long long capped_shear_steps_ = 0, shear_steps_ = 0;
    ResidualHistogram residual_histogram_;
    bool record_row_residuals_ = false;
    std::vector<double> row_residuals_;

    // Accumulator of the sample in progress.
    Sample acc_;
    int acc_steps_ = 0;
    double next_sample_strain_ = 0.0;
    std::vector<Sample> samples_;
    LayerProfile profile_;
};

}  // namespace granular
