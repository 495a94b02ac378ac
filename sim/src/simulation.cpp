#include "granular/simulation.hpp"

#include "granular/preparation.hpp"
#include "granular/thread_share.hpp"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cmath>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>

namespace granular {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Image labels refer to the geometry before the step; after the offset wraps
// and grains are wrapped back into the box, relabel so that warm starting
// still matches the same physical pair of grains.
void relabel(std::vector<WarmStartEntry>& warm, const std::vector<WrapCount>& wraps,
             int offset_wraps) {
    bool changed = offset_wraps != 0;
    for (WarmStartEntry& e : warm) {
        e.image.kx += e.image.ky * offset_wraps;
        const WrapCount& wi = wraps[e.i];
        const WrapCount& wj = wraps[e.j];
        const int dx = wi[0] - wj[0], dy = wi[1] - wj[1], dz = wi[2] - wj[2];
        if (dx | dy | dz) {
            e.image.kx += dx;
            e.image.ky += dy;
            e.image.kz += dz;
            changed = true;
        }
    }
    if (changed)
        std::sort(warm.begin(), warm.end(), [](const WarmStartEntry& a, const WarmStartEntry& b) {
            return contact_key_less(a.i, a.j, a.image, b.i, b.j, b.image);
        });
}

}  // namespace

FrictionField friction_field(const Config& c) {
    FrictionField f;
    f.mu_lower = c.contact.friction;
    f.mu_upper = c.contact.friction_upper.value_or(c.contact.friction);
    f.interface_fraction = c.contact.interface.value_or(1.0);
    return f;
}

Simulation::Simulation(const Config& config) : Simulation(config, {}, {}) {
    InitialState s = random_gas(config_);
    grains_ = std::move(s.grains);
    cell_ = s.cell;
    // The cell list needs three interaction ranges per box length; check the
    // dense box (Ly at solid fraction 0.66) now, before any output is written.
    const double Ly_dense = cell_.Ly * 0.3 / 0.66;
    const double shortest = std::min({cell_.Lx, cell_.Lz, Ly_dense});
    const double needed = 3.0 * (2.0 * config_.grains.radius_max + 0.05 * config_.grains.radius_min);
    if (shortest < needed)
        throw ConfigError("box too small: " + std::to_string(config_.grains.count) +
                          " grains give a shortest box length of about " +
                          std::to_string(shortest) + ", the neighbour search needs " +
                          std::to_string(needed) + "; use more grains or another box.aspect");
    solid_volume_ = grains_.solid_volume();
    barostat_.mass = config_.numerics.barostat_mass * grains_.total_mass();
}

Simulation::Simulation(const Config& config, Grains grains, ShearedCell cell)
    : config_(config), grains_(std::move(grains)), cell_(cell),
      friction_(friction_field(config)), profile_(config.output.layers) {
    dt_ = config_.time_step();
    shear_rate_ = config_.shear_rate();
    solid_volume_ = grains_.solid_volume();
    barostat_.mass = config_.numerics.barostat_mass * std::max(grains_.total_mass(), 1e-300);
    set_threads(config_.numerics.threads);
    barostat_.target_pressure = config_.drive.pressure;
    if (config_.numerics.preparation_time <= 0.0) phase_ = Phase::Shear;
    next_sample_strain_ = config_.output.sample_strain;
    require_finite_state(all_finite(grains_) && std::isfinite(cell_.Ly) &&
                             std::isfinite(cell_.Ly_rate) && std::isfinite(cell_.shear_offset),
                         "initial state");
}

bool Simulation::all_finite(const Grains& grains) {
    for (std::size_t i = 0; i < grains.size(); ++i)
        if (!grains.position[i].allFinite() || !grains.velocity[i].allFinite() ||
            !grains.spin[i].allFinite())
            return false;
    return true;
}

void Simulation::require_finite_state(bool finite, const char* what) const {
    if (finite) return;
    throw std::runtime_error("the state is not finite (" + std::string(what) + ") at step " +
                             std::to_string(steps_) + ", strain " + std::to_string(strain_) +
                             ": the run blew up; nothing after this step is written");
}

double Simulation::margin() const {
    // Largest distance any pair can approach within one step (with a factor
    // 2 for the acceleration the step itself may bring), from the velocities
    // relative to the local streaming flow plus the largest streaming
    // difference between the layers two touching grains can sit in. Spin is
    // left out: it moves contact points, not centres.
    const int layers = 20;
    const std::vector<double> stream = layer_mean_vx(grains_, cell_, layers);
    double fluct = 0.0, r_max = 0.0;
    for (std::size_t i = 0; i < grains_.size(); ++i) {
        Vec3 dv = grains_.velocity[i];
        int l = static_cast<int>(std::floor(grains_.position[i].y() / cell_.Ly * layers));
        l = std::clamp(l, 0, layers - 1);
        dv.x() -= stream[l];
        fluct = std::max(fluct, dv.norm());
        r_max = std::max(r_max, grains_.radius[i]);
    }
    // Across the Lees–Edwards boundary the layer above the top one is the
    // bottom one, moving with +v_shear.
    double jump = std::abs(stream[0] + cell_.v_shear - stream[layers - 1]);
    for (int l = 0; l + 1 < layers; ++l) jump = std::max(jump, std::abs(stream[l + 1] - stream[l]));
    const double layer_height = cell_.Ly / layers;
    const double layers_spanned = std::ceil(2.0 * r_max / layer_height) + 1.0;
    const double v_rel = 2.0 * fluct + layers_spanned * jump +
                         std::abs(cell_.dilation_rate()) * 2.0 * r_max;
    return std::max(0.01 * config_.grains.radius_min, 2.0 * dt_ * v_rel);
}

void Simulation::number_grains_by_height() {
    // Grains numbered in the order of z, once, when the shear starts: the
    // strips of the contact solve are slabs in z, so each thread then writes
    // velocities that lie together in memory, and two threads rarely write
    // the same cache line. (Grains drift little in z over a run.) The
    // numbering is part of the state, the same for any thread count.
    std::vector<int> order(grains_.size());
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = static_cast<int>(k);
    std::stable_sort(order.begin(), order.end(), [this](int a, int b) {
        return grains_.position[a].z() < grains_.position[b].z();
    });
    grains_.reorder(order);
    memory_order_ = order;
    warm_.clear();
    verlet_.invalidate();
}

double Simulation::residual_velocity_scale() const {
    return shear_rate_ * config_.mean_diameter();
}

StoppingCriterion Simulation::stopping_criterion() const {
    if (stopping_override_) return *stopping_override_;
    const NumericsConfig& n = config_.numerics;
    StoppingCriterion stop;
    stop.rule = n.stopping_rule == "stress" ? StoppingRule::Stress : StoppingRule::Impulse;
    // The velocity rule needs gamma_dot d, a scale of the shear: the
    // preparation keeps the impulse rule.
    if (n.stopping_rule == "velocity" && phase_ != Phase::Preparation) {
        stop.rule = StoppingRule::Velocity;
        stop.velocity_tolerance = n.velocity_tolerance * residual_velocity_scale();
        stop.residual_check_interval = n.residual_check_interval;
    }
    stop.stress_tolerance = n.stress_tolerance;
    stop.penetration_tolerance = n.penetration_tolerance * config_.mean_diameter();
    stop.impulse_tolerance = phase_ == Phase::Preparation ? n.tolerance : config_.shear_tolerance();
    stop.max_sweeps = n.max_sweeps;
    stop.conjugate_gradient = n.acceleration == "conjugate_gradient";
    return stop;
}

StepReport Simulation::step(const StepControl& control) {
    StepReport report;
    auto t_start = Clock::now();
    const double r_max = config_.grains.radius_max;
    cell_.v_shear = control.shear ? 2.0 * shear_rate_ * cell_.Ly : 0.0;
    // The cutoff may not exceed what three cells per box length allow; a
    // capped margin can only miss a contact for one step (seen as overlap).
    const double shortest = std::min({cell_.Lx, cell_.Ly, cell_.Lz});
    const double cutoff_cap = std::max(0.0, shortest / 3.0 * (1.0 - 1e-9) - 2.0 * r_max);
    const double gap_cutoff = std::min(margin(), cutoff_cap);
    last_gap_cutoff_ = gap_cutoff;
    const double list_cutoff =
        std::min(gap_cutoff + config_.numerics.skin * config_.mean_diameter(), cutoff_cap);
    const std::vector<CandidatePair>& pairs =
        verlet_.candidates(cell_, grains_, gap_cutoff, list_cutoff, r_max);
    solver_.build(cell_, grains_, pairs, gap_cutoff, friction_, dt_,
                  config_.numerics.overlap_correction, warm_);
    report.search_seconds = seconds_since(t_start);

    auto t_solve = Clock::now();
    const std::clock_t cpu_solve = std::clock();
    BarostatState baro = barostat_;
    baro.enabled = control.barostat;
    baro.max_rate = control.max_dilation_rate * cell_.Ly;
    if (!control.barostat) cell_.Ly_rate = 0.0;
    const SolveStats stats = solver_.solve(cell_, grains_, baro, dt_, stopping_criterion());
    report.solve_seconds = seconds_since(t_solve);
    solve_cpu_seconds += static_cast<double>(std::clock() - cpu_solve) / CLOCKS_PER_SEC;
    contact_updates += static_cast<long long>(solver_.rows().size()) * stats.sweeps;

    auto t_other = Clock::now();
    // The residual of a shear step (the preparation's is not reported).
    if (control.shear) {
        const ContactResidual r =
            solver_.solved_residual(cell_, record_row_residuals_ ? &row_residuals_ : nullptr);
        const double scale = residual_velocity_scale();
        report.velocity_residual_rms = r.rms() / scale;
        report.velocity_residual_max = r.max / scale;
        if (record_row_residuals_)
            for (double& v : row_residuals_) v /= scale;
    }
    report.capped = !stats.converged;
    report.sweeps = stats.sweeps;
    report.residual = stats.residual;
    report.candidates = static_cast<int>(solver_.rows().size());
    // The drift, the stress and the warm-start list: the list reads only
    // the rows, which the others do not write, so with two threads it is
    // made side by side with them.
    const int team = grain_team(solver_.threads(), static_cast<int>(grains_.size()));
    // The momentum sum of the drift sees every velocity (a non-finite one
    // makes it non-finite); the residual above sees every contact's spins.
    bool drift_finite = true;
#pragma omp parallel sections num_threads(team) if (team > 1)
    {
#pragma omp section
        {
            // Galilean drift: a uniform velocity changes no relative
            // velocity, but a drifting mean v_y would bias the kinetic
            // stress and the layer profiles; keep the centre of mass at rest
            // relative to the centred shear profile.
            Vec3 p = Vec3::Zero();
            double m_total = 0.0;
            for (std::size_t i = 0; i < grains_.size(); ++i) {
                const double m = grains_.mass(i);
                Vec3 v = grains_.velocity[i];
                v.x() -= cell_.v_shear * (grains_.position[i].y() / cell_.Ly - 0.5);
                p += m * v;
                m_total += m;
            }
            const Vec3 drift = p / m_total;
            drift_finite = drift.allFinite();
            for (Vec3& v : grains_.velocity) v -= drift;
            report.max_overlap = solver_.max_overlap();
            if (control.measure_stress) {
                const std::vector<double> stream =
                    layer_mean_vx(grains_, cell_, config_.output.layers);
                report.stress = stress_tensor(solver_, grains_, cell_, dt_, stream);
            }
        }
#pragma omp section
        {
            // The list holds the rows with a non-zero impulse: the active contacts.
            solver_.export_warm_start(warm_);
            report.contacts = static_cast<int>(warm_.size());
        }
    }

    require_finite_state(drift_finite && std::isfinite(report.velocity_residual_rms) &&
                             std::isfinite(cell_.Ly_rate) && std::isfinite(cell_.Ly),
                         "velocities after the contact solve");
    // Positions: explicit update with the new velocities (Moreau–Jean with
    // theta = 1); y follows the box affinely.
    const ShearedCell cell_before = cell_;
    const double Ly_old = cell_.Ly;
    const double Ly_new = Ly_old + dt_ * cell_.Ly_rate;
    const double stretch = Ly_new / Ly_old;
    // The box first (the move reads none of it), then each grain moved and
    // wrapped into the new box in one pass.
    cell_.Ly = Ly_new;
    const int offset_wraps = cell_.advance_offset(dt_);
    const int n = static_cast<int>(grains_.size());
    std::vector<WrapCount> wraps(grains_.size());
    double moved_sum = 0.0;  // sum of the new coordinates: finite iff each one is
#pragma omp parallel for num_threads(team) schedule(static) if (team > 1) reduction(+ : moved_sum)
    for (int i = 0; i < n; ++i) {
        Vec3& x = grains_.position[i];
        x += dt_ * grains_.velocity[i];
        x.y() *= stretch;
        moved_sum += x.sum();
        wraps[i] = cell_.wrap(x, grains_.velocity[i]);
    }
    require_finite_state(std::isfinite(moved_sum), "positions after the move");
    verlet_.advance(cell_before, grains_, dt_, Ly_new, team);
    relabel(warm_, wraps, offset_wraps);
    report.other_seconds = seconds_since(t_other);

    search_seconds += report.search_seconds;
    solve_seconds += report.solve_seconds;
    other_seconds += report.other_seconds;
    ++steps_;
    time_ += dt_;
    total_sweeps_ += stats.sweeps;
    if (!stats.converged) ++unconverged_steps_;
    max_overlap_seen_ = std::max(max_overlap_seen_, report.max_overlap);
    return report;
}

bool Simulation::advance() {
    if (phase_ == Phase::Done) return false;
    if (phase_ == Phase::Preparation) {
        StepControl c;
        c.shear = false;
        c.measure_stress = false;
        // The gas is compressed by the barostat; capping the compression rate
        // keeps the piston from hitting the forming packing at high speed.
        c.max_dilation_rate = 0.02 / config_.time_unit();
        step(c);
        prep_time_ += dt_;
        if (prep_time_ >= config_.numerics.preparation_time * config_.time_unit()) {
            phase_ = Phase::Shear;
            number_grains_by_height();
            // Start shearing from the homogeneous profile (an initial condition
            // only: from here on the boundary alone drives the flow).
            const double v_shear = 2.0 * shear_rate_ * cell_.Ly;
            for (std::size_t i = 0; i < grains_.size(); ++i)
                grains_.velocity[i].x() = v_shear * (grains_.position[i].y() / cell_.Ly - 0.5);
            max_overlap_seen_ = 0.0;
        }
        return false;
    }
    StepControl c;
    const StepReport r = step(c);
    strain_ += shear_rate_ * dt_;
    acc_.stress += r.stress;
    acc_.phi += solid_volume_ / cell_.volume();
    acc_.Ly += cell_.Ly;
    acc_.sweeps += r.sweeps;
    acc_.residual = std::max(acc_.residual, r.residual);
    // Summed as rms^2 while the sample is open (finish_sample takes the root).
    acc_.velocity_residual_rms += r.velocity_residual_rms * r.velocity_residual_rms;
    acc_.velocity_residual_max = std::max(acc_.velocity_residual_max, r.velocity_residual_max);
    ++shear_steps_;
    if (r.capped) ++capped_shear_steps_;
    residual_histogram_.add(r.velocity_residual_rms, r.velocity_residual_max);
    acc_.max_overlap = std::max(acc_.max_overlap, r.max_overlap);
    acc_.contacts = r.contacts;
    ++acc_steps_;
    if (strain_ > config_.transient_strain()) {
        const std::vector<double> stream = layer_mean_vx(grains_, cell_, config_.output.layers);
        profile_.accumulate(grains_, cell_, solver_, dt_, stream, dt_,
                            grain_team(solver_.threads(), static_cast<int>(grains_.size())));
    }
    if (strain_ + 1e-12 >= next_sample_strain_) {
        finish_sample();
        next_sample_strain_ += config_.output.sample_strain;
        if (strain_ + 1e-12 >= config_.drive.strain) phase_ = Phase::Done;
        return true;
    }
    return false;
}

void Simulation::finish_sample() {
    const double n = std::max(acc_steps_, 1);
    Sample s = acc_;
    s.t = time_;
    s.gamma = strain_;
    s.stress /= n;
    s.phi /= n;
    s.Ly /= n;
    s.sweeps /= n;
    s.velocity_residual_rms = std::sqrt(s.velocity_residual_rms / n);
    const double syy = s.stress(1, 1);
    s.inertia = syy > 0.0 ? shear_rate_ * config_.mean_diameter() *
                                std::sqrt(config_.grains.density / syy)
                          : std::nan("");
    samples_.push_back(s);
    acc_ = Sample{};
    acc_steps_ = 0;
}

// ---- checkpoints: raw binary of the full state (same build only) ----
namespace {
template <class T>
void put(std::ostream& o, const T& v) {
    o.write(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <class T>
void get(std::istream& i, T& v) {
    i.read(reinterpret_cast<char*>(&v), sizeof(T));
}
template <class T>
void put_vec(std::ostream& o, const std::vector<T>& v) {
    const uint64_t n = v.size();
    put(o, n);
    o.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
}
template <class T>
void get_vec(std::istream& i, std::vector<T>& v) {
    uint64_t n = 0;
    get(i, n);
    if (n > (1ull << 34)) throw std::runtime_error("checkpoint is corrupt");
    v.resize(n);
    i.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
}
}  // namespace

void Simulation::save(std::ostream& o) const {
    put(o, cell_);
    put_vec(o, grains_.position);
    put_vec(o, grains_.velocity);
    put_vec(o, grains_.spin);
    put_vec(o, grains_.radius);
    put_vec(o, memory_order_);
    put_vec(o, warm_);
    put(o, phase_);
    put(o, steps_);
    put(o, time_);
    put(o, prep_time_);
    put(o, strain_);
    put(o, max_overlap_seen_);
    put(o, total_sweeps_);
    put(o, unconverged_steps_);
    put(o, capped_shear_steps_);
    put(o, shear_steps_);
    put(o, residual_histogram_);
    put(o, next_sample_strain_);
    put(o, contact_updates);
    put(o, search_seconds);
    put(o, solve_seconds);
    put(o, other_seconds);
    put_vec(o, samples_);
    put_vec(o, const_cast<LayerProfile&>(profile_).raw());
    put(o, const_cast<LayerProfile&>(profile_).raw_weight());
}

void Simulation::load(std::istream& in) {
    get(in, cell_);
    std::vector<Vec3> position, velocity, spin;
    get_vec(in, position);
    get_vec(in, velocity);
    get_vec(in, spin);
    std::vector<double> radius;
    get_vec(in, radius);
    get_vec(in, memory_order_);
    // The grains as the config makes them, numbered as in the checkpoint.
    if (!memory_order_.empty()) {
        const int n = static_cast<int>(grains_.size());
        if (static_cast<int>(memory_order_.size()) != n ||
            std::any_of(memory_order_.begin(), memory_order_.end(),
                        [n](int k) { return k < 0 || k >= n; }))
            throw std::runtime_error("checkpoint does not match the config");
        grains_.reorder(memory_order_);
    }
    if (radius != grains_.radius) throw std::runtime_error("checkpoint does not match the config");
    grains_.position = std::move(position);
    grains_.velocity = std::move(velocity);
    grains_.spin = std::move(spin);
    if (!all_finite(grains_)) throw std::runtime_error("checkpoint is corrupt (a non-finite grain)");
    verlet_.invalidate();
    get_vec(in, warm_);
    get(in, phase_);
    get(in, steps_);
    get(in, time_);
    get(in, prep_time_);
    get(in, strain_);
    get(in, max_overlap_seen_);
    get(in, total_sweeps_);
    get(in, unconverged_steps_);
    get(in, capped_shear_steps_);
    get(in, shear_steps_);
    get(in, residual_histogram_);
    get(in, next_sample_strain_);
    get(in, contact_updates);
    get(in, search_seconds);
    get(in, solve_seconds);
    get(in, other_seconds);
    get_vec(in, samples_);
    get_vec(in, profile_.raw());
    get(in, profile_.raw_weight());
    if (!in) throw std::runtime_error("checkpoint is truncated");
    acc_ = Sample{};
    acc_steps_ = 0;
}

}  // namespace granular
