#include "granular/run_output.hpp"

#include "granular/config_bounds.hpp"
#include "granular/finite_output.hpp"
#include "granular/row_blocks.hpp"

#include <nlohmann/json.hpp>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#ifndef GRANULAR_VERSION
#define GRANULAR_VERSION "0.0.0"
#endif
#include "granular_git_describe.hpp"  // generated at build time (sim/git_describe.cmake)
#ifndef GRANULAR_BUILD_TYPE
#define GRANULAR_BUILD_TYPE "unknown"
#endif

namespace granular {

const std::vector<std::string> kResultFiles = {"config.toml", "timeseries.csv", "profile.csv",
                                                "snapshot.csv", "summary.json"};

namespace {

std::ostringstream text_stream() {
    std::ostringstream out;
    out.precision(10);
    return out;
}

void write_text(const std::string& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary);
    out << text;
    out.close();
    if (!out) throw std::runtime_error("cannot write " + path);
}

// Non-finite values stay in the JSON (rendered as null) so that the check
// before writing names them, instead of being hidden.
nlohmann::json mean_err(const MeanWithError& m) { return {{"mean", m.mean}, {"err", m.err}}; }

std::vector<Sample> steady_samples(const Simulation& sim) {
    std::vector<Sample> out;
    const double transient = sim.config().transient_strain();
    // A sample counts if it starts after the transient.
    const double width = sim.config().output.sample_strain;
    for (const Sample& s : sim.samples())
        if (s.gamma - width >= transient - 1e-9) out.push_back(s);
    return out;
}

std::string env_or_empty(const char* name) {
    const char* value = std::getenv(name);
    return value ? value : "";
}

// Where the run executed, for provenance: a Slurm task is recognised by the
// variables Slurm sets in every job, so the command line stays the same for
// every executor (the pipeline runs exactly one command per run).
nlohmann::json executor_description() {
    const std::string job = env_or_empty("SLURM_JOB_ID");
    if (job.empty()) return {{"name", "local"}};
    return {{"name", "slurm"},
            {"job_id", job},
            {"array_job_id", env_or_empty("SLURM_ARRAY_JOB_ID")},
            {"array_task_id", env_or_empty("SLURM_ARRAY_TASK_ID")},
            {"node", env_or_empty("SLURMD_NODENAME")}};
}

std::string host_name() {
    char buf[256] = {0};
    if (gethostname(buf, sizeof(buf) - 1) != 0) return "unknown";
    return buf;
}

}  // namespace

std::string simulator_version() {
    // The release number plus a fingerprint of every default value: a change
    // of a default changes results, so it must change the version that the
    // pipeline's run cache hashes.
    // The fewest grains for which the default output.layers is valid.
    const long long grains = OutputConfig{}.layers * bounds::kMinGrainsPerLayer;
    const Config reference = parse_config(
        "[grains]\ncount = " + std::to_string(grains) +
            "\nradius_min = 1\n[contact]\nfriction = 0\n"
            "[drive]\ninertia = 1\nstrain = 1\n",
        "defaults");
    uint32_t h = 2166136261u;  // FNV-1a
    for (unsigned char ch : resolved_toml(reference, /*with_writer_keys=*/false)) h = (h ^ ch) * 16777619u;
    char buf[16];
    std::snprintf(buf, sizeof buf, "%08x", h);
    return std::string(GRANULAR_VERSION) + "+d" + buf;
}
std::string git_describe() { return GRANULAR_GIT_DESCRIBE; }
std::string build_description() {
#if defined(__clang__)
    const std::string compiler = std::string("clang ") + __clang_version__;
#elif defined(__GNUC__)
    const std::string compiler = std::string("gcc ") + __VERSION__;
#else
    const std::string compiler = "unknown compiler";
#endif
    return compiler + ", " + GRANULAR_BUILD_TYPE + ", " + RowBlocks::instruction_set();
}

std::string timeseries_csv(const Simulation& sim) {
    auto out = text_stream();
    out << "t,gamma,Ly,phi,sxx,syy,szz,sxy,sxz,syz,inertia,contacts,sweeps,residual,max_overlap,"
           "velocity_residual_rms,velocity_residual_max\n";
    const double d = sim.config().mean_diameter();
    for (const Sample& s : sim.samples()) {
        const Mat3& S = s.stress;
        out << s.t << ',' << s.gamma << ',' << s.Ly << ',' << s.phi << ',' << S(0, 0) << ','
            << S(1, 1) << ',' << S(2, 2) << ',' << 0.5 * (S(0, 1) + S(1, 0)) << ','
            << 0.5 * (S(0, 2) + S(2, 0)) << ',' << 0.5 * (S(1, 2) + S(2, 1)) << ',' << s.inertia
            << ',' << s.contacts << ',' << s.sweeps << ',' << s.residual << ','
            << s.max_overlap / d << ',' << s.velocity_residual_rms << ','
            << s.velocity_residual_max << '\n';
    }
    return out.str();
}

std::string profile_csv(const Simulation& sim) {
    auto out = text_stream();
    double Ly_mean = 0.0;
    const auto steady = steady_samples(sim);
    for (const Sample& s : steady) Ly_mean += s.Ly;
    Ly_mean = steady.empty() ? sim.cell().Ly : Ly_mean / static_cast<double>(steady.size());
    const Config& c = sim.config();
    const FrictionField f = friction_field(c);
    out << "y,y_frac,vx,shear_rate_ratio,phi,tau,syy,friction,"
           "vx_err,shear_rate_ratio_err,phi_err,tau_err,syy_err\n";
    const auto rows = sim.profile().rows(c.drive.pressure);
    const auto errs = sim.profile().row_errors(c.drive.pressure);
    for (std::size_t l = 0; l < rows.size(); ++l) {
        const auto& r = rows[l];
        const auto& e = errs[l];
        out << r.y_frac * Ly_mean << ',' << r.y_frac << ',' << r.vx_over_vshear << ','
            << r.shear_rate_ratio << ',' << r.phi << ',' << r.tau << ',' << r.syy << ','
            << f.at(r.y_frac, 1.0) << ',' << e.vx_over_vshear << ',' << e.shear_rate_ratio
            << ',' << e.phi << ',' << e.tau << ',' << e.syy << '\n';
    }
    return out.str();
}

std::string snapshot_csv(const Simulation& sim) {
    auto out = text_stream();
    out << "x,y,z,radius,vx\n";
    const Grains& g = sim.grains();
    for (std::size_t i = 0; i < g.size(); ++i)
        out << g.position[i].x() << ',' << g.position[i].y() << ',' << g.position[i].z() << ','
            << g.radius[i] << ',' << g.velocity[i].x() << '\n';
    return out.str();
}

std::string summary_json(const Simulation& sim, const RunInfo& info) {
    const auto steady = steady_samples(sim);
    std::vector<double> phi, mu, sxx, szz, syy, Lx, Ly, Lz;
    for (const Sample& s : steady) {
        const Mat3& S = s.stress;
        const double sxy = 0.5 * (S(0, 1) + S(1, 0));
        phi.push_back(s.phi);
        syy.push_back(S(1, 1));
        mu.push_back(-sxy / S(1, 1));
        sxx.push_back(S(0, 0) / S(1, 1));
        szz.push_back(S(2, 2) / S(1, 1));
        Ly.push_back(s.Ly);
    }
    const Config& c = sim.config();
    const MeanWithError syy_m = block_average(syy);
    const double d = c.mean_diameter();
    nlohmann::json j;
    j["phi"] = mean_err(block_average(phi));
    j["mu_eff"] = mean_err(block_average(mu));
    j["sxx_syy"] = mean_err(block_average(sxx));
    j["szz_syy"] = mean_err(block_average(szz));
    j["syy"] = mean_err(syy_m);
    j["inertia"] = c.shear_rate() * d * std::sqrt(c.grains.density / syy_m.mean);
    j["inertia_imposed"] = c.inertia();
    j["shear_rate"] = c.shear_rate();
    j["strain"] = sim.strain();
    j["transient"] = c.transient_strain();
    j["n_grains"] = c.grains.count;
    j["n_samples"] = steady.size();
    j["box"] = {sim.cell().Lx, block_average(Ly).mean, sim.cell().Lz};
    j["final_box"] = {sim.cell().Lx, sim.cell().Ly, sim.cell().Lz};
    j["shear_offset"] = sim.cell().shear_offset;
    j["max_overlap"] = sim.max_overlap_seen() / d;
    j["unconverged_steps"] = sim.unconverged_steps();
    j["shear_steps"] = sim.shear_steps();
    j["capped_shear_steps"] = sim.capped_shear_steps();
    j["capped_fraction"] = sim.shear_steps() > 0 ? static_cast<double>(sim.capped_shear_steps()) /
                                                       static_cast<double>(sim.shear_steps())
                                                 : 0.0;
    {
        // The final velocity residual of the shear steps (units of
        // gamma_dot d): quantiles over the steps of each step's rms and max
        // over its contacts, read off a log histogram (upper bin edges).
        const ResidualHistogram& h = sim.residual_histogram();
        const auto quantiles = [](const long long (&counts)[ResidualHistogram::kBins]) {
            return nlohmann::json{{"p50", ResidualHistogram::quantile(counts, 0.5)},
                                  {"p90", ResidualHistogram::quantile(counts, 0.9)},
                                  {"p99", ResidualHistogram::quantile(counts, 0.99)},
                                  {"p100", ResidualHistogram::quantile(counts, 1.0)}};
        };
        nlohmann::json dist = {{"rms", quantiles(h.rms)}, {"max", quantiles(h.max)}};
        dist["units"] = "gamma_dot * mean diameter; upper edges of bins 10^0.25 wide";
        j["velocity_residual"] = dist;
    }
    j["mean_sweeps"] = sim.steps() > 0 ? sim.total_sweeps() / static_cast<double>(sim.steps()) : 0.0;
    j["steps"] = sim.steps();
    j["dt"] = sim.dt();
    j["diameter"] = d;
    j["diameter_definition"] = "mean diameter radius_min + radius_max";
    j["wall_seconds"] = info.wall_seconds;
    j["solver_seconds"] = sim.solve_seconds;
    j["search_seconds"] = sim.search_seconds;
    j["contact_updates"] = sim.contact_updates;
    return j.dump(2) + '\n';
}

void write_timeseries_csv(const std::string& path, const Simulation& sim) {
    const std::string text = timeseries_csv(sim);
    require_finite_csv("timeseries.csv", text);
    write_text(path, text);
}

void write_run_outputs(const std::string& dir, const Simulation& sim, const RunInfo& info) {
    namespace fs = std::filesystem;
    const std::vector<std::pair<std::string, std::string>> files = {
        {"timeseries.csv", timeseries_csv(sim)},
        {"profile.csv", profile_csv(sim)},
        {"snapshot.csv", snapshot_csv(sim)},
        {"summary.json", summary_json(sim, info)}};
    for (const auto& [name, text] : files) {
        if (name.size() > 5 && name.compare(name.size() - 5, 5, ".json") == 0)
            require_finite_json(name, text);
        else
            require_finite_csv(name, text);
    }
    for (const auto& [name, text] : files) write_text((fs::path(dir) / name).string(), text);
    // Every file of the folder, frames included, as they are now on disk.
    nlohmann::json sizes = nlohmann::json::object();
    for (const auto& entry : fs::recursive_directory_iterator(dir)) {
        const std::string name = fs::relative(entry.path(), dir).generic_string();
        if (entry.is_regular_file() && name != "manifest.json" && name != "checkpoint.bin")
            sizes[name] = entry.file_size();
    }
    for (const std::string& name : kResultFiles)
        if (!sizes.contains(name)) throw std::logic_error("result file " + name + " not written");

    nlohmann::json j;
    j["simulator"] = "granular-shear";
    j["version"] = simulator_version();
    j["git_describe"] = git_describe();
    j["build"] = build_description();
    j["seed"] = sim.config().grains.seed;
    j["threads"] = sim.solver().threads();
    j["host"] = host_name();
    j["executor"] = executor_description();
    j["started_at"] = info.started_at;
    j["wall_seconds"] = info.wall_seconds;
    j["files"] = sizes;
    const std::string manifest = j.dump(2) + '\n';
    require_finite_json("manifest.json", manifest);
    write_text((fs::path(dir) / "manifest.json").string(), manifest);
}

}  // namespace granular
