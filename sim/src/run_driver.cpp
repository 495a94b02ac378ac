#include "granular/run_driver.hpp"

#include "granular/run_output.hpp"
#include "granular/simulation.hpp"
#include "granular/trajectory_writer.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

namespace granular {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;
// 02: the frame writer's state follows the simulation's; 03: the count of
// steps stopped by max_sweeps (0.7); 04: the capped shear steps and the
// histogram of the velocity residual, and the instruction set of the build (0.7.2);
// 05: the same bytes, but the frames of trajectory.xyz carry masses and momenta,
// so a run begun by an 04 build is refused rather than continued with frames
// of two layouts in one file.
constexpr char kCheckpointMagic[8] = {'G', 'S', 'C', 'K', 'P', 'T', '0', '5'};

std::string utc_now() {
    std::time_t t = std::time(nullptr);
    char buf[32];
    std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
    return buf;
}

std::string read_file(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

void write_text_atomically(const fs::path& p, const std::string& text) {
    const fs::path tmp = p.string() + ".tmp";
    {
        std::ofstream out(tmp, std::ios::binary);
        out << text;
        if (!out) throw std::runtime_error("cannot write " + tmp.string());
    }
    fs::rename(tmp, p);
}

// The checkpoint carries the resolved config so that a resume with a
// different config is refused instead of silently mixing two runs.
void save_checkpoint(const fs::path& dir, const Simulation& sim, const TrajectoryWriter& writer,
                     const std::string& config_text,
                     double wall_seconds, const std::string& started_at) {
    std::ostringstream o(std::ios::binary);
    o.write(kCheckpointMagic, 8);
    const uint64_t n = config_text.size();
    o.write(reinterpret_cast<const char*>(&n), sizeof n);
    o << config_text;
    o.write(reinterpret_cast<const char*>(&wall_seconds), sizeof wall_seconds);
    const uint64_t m = started_at.size();
    o.write(reinterpret_cast<const char*>(&m), sizeof m);
    o << started_at;
    const std::string isa = RowBlocks::instruction_set();
    const uint64_t k = isa.size();
    o.write(reinterpret_cast<const char*>(&k), sizeof k);
    o << isa;
    sim.save(o);
    writer.save(o);
    write_text_atomically(dir / "checkpoint.bin", o.str());
    write_timeseries_csv((dir / "timeseries.csv").string(), sim);
}

void load_checkpoint(const fs::path& dir, Simulation& sim, TrajectoryWriter& writer,
                     const std::string& config_text,
                     double& wall_seconds, std::string& started_at) {
    const fs::path file = dir / "checkpoint.bin";
    if (!fs::exists(file))
        throw std::runtime_error("--resume: no checkpoint in " + dir.string());
    std::istringstream in(read_file(file), std::ios::binary);
    char magic[8];
    in.read(magic, 8);
    if (!in || std::string(magic, 8) != std::string(kCheckpointMagic, 8))
        throw std::runtime_error(file.string() +
                                 " is not a checkpoint of this simulator version: remove it to restart");
    uint64_t n = 0;
    in.read(reinterpret_cast<char*>(&n), sizeof n);
    if (n > (1u << 20)) throw std::runtime_error(file.string() + " is corrupt");
    std::string saved(n, '\0');
    in.read(saved.data(), static_cast<std::streamsize>(n));
    if (saved != config_text)
        throw std::runtime_error("--resume: the config differs from the one of the interrupted run in " +
                                 dir.string());
    in.read(reinterpret_cast<char*>(&wall_seconds), sizeof wall_seconds);
    uint64_t m = 0;
    in.read(reinterpret_cast<char*>(&m), sizeof m);
    if (m > 256) throw std::runtime_error(file.string() + " is corrupt");
    started_at.assign(m, '\0');
    in.read(started_at.data(), static_cast<std::streamsize>(m));
    // A build for another instruction set rounds differently: the resumed
    // run would not be the one that was interrupted.
    uint64_t k = 0;
    in.read(reinterpret_cast<char*>(&k), sizeof k);
    if (!in || k > 64) throw std::runtime_error(file.string() + " is corrupt");
    std::string isa(k, '\0');
    in.read(isa.data(), static_cast<std::streamsize>(k));
    if (isa != RowBlocks::instruction_set())
        throw std::runtime_error("--resume: " + file.string() + " was written by a build for " +
                                 isa + ", this one is for " + RowBlocks::instruction_set() +
                                 ": resume with that build, or remove the folder to restart");
    sim.load(in);
    writer.load(in);
}

std::string format_duration(double s) {
    if (!std::isfinite(s) || s < 0) return "?";
    char buf[32];
    const long t = static_cast<long>(s + 0.5);
    if (t >= 3600) std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, (t % 3600) / 60);
    else if (t >= 60) std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
    else std::snprintf(buf, sizeof buf, "%lds", t);
    return buf;
}

}  // namespace

int run_simulation(const Config& config, const RunOptions& options) {
    const fs::path out(options.out_dir);
    const fs::path partial = out.string() + ".partial";
    if (fs::exists(out))
        throw std::runtime_error("output folder " + out.string() +
                                 " already exists (a finished run); choose another --out");
    const std::string config_text = resolved_toml(config);

    Simulation sim(config);
    TrajectoryWriter writer(partial, config);
    double wall_before = 0.0;
    std::string started_at = utc_now();
    if (options.resume) {
        load_checkpoint(partial, sim, writer, config_text, wall_before, started_at);
    } else {
        if (fs::exists(partial))
            throw std::runtime_error(partial.string() +
                                     " exists (an interrupted run): use --resume or remove it");
        fs::create_directories(partial);
        write_text_atomically(partial / "config.toml", config_text);
        writer.create();
    }

    const auto t_start = Clock::now();
    auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - t_start).count(); };
    double last_checkpoint = 0.0, last_progress = -1e9;
    const double strain_at_start = sim.strain();
    const double prep_total = config.numerics.preparation_time * config.time_unit();
    const double steps_estimate = config.estimated_steps().total();

    try {
    while (sim.phase() != Simulation::Phase::Done) {
        const bool sample_done = sim.advance();
        if (sample_done) writer.after_sample(sim);
        const bool safe_point = sample_done || sim.phase() == Simulation::Phase::Preparation;
        const double now = elapsed();
        if (safe_point && options.stop_requested && options.stop_requested->load()) {
            save_checkpoint(partial, sim, writer, config_text, wall_before + now, started_at);
            if (!options.quiet)
                std::cerr << "\nstopped at strain " << sim.strain() << "; checkpoint written, "
                          << "continue with --resume\n";
            return 3;
        }
        if (safe_point && now - last_checkpoint >= config.output.checkpoint_seconds &&
            sim.phase() != Simulation::Phase::Done) {
            save_checkpoint(partial, sim, writer, config_text, wall_before + now, started_at);
            last_checkpoint = now;
        }
        if (!options.quiet && now - last_progress >= 2.0) {
            last_progress = now;
            char line[256];
            if (sim.phase() == Simulation::Phase::Preparation) {
                std::snprintf(line, sizeof line,
                              "\rpreparing: t = %.0f / %.0f, phi = %.3f, step %lld / ~%.3g, "
                              "%.0f steps/s      ",
                              sim.time(), prep_total, sim.solid_fraction(), sim.steps(),
                              steps_estimate, sim.steps() / std::max(now, 1e-9));
            } else {
                const double done = sim.strain() - strain_at_start;
                const double rate = done / std::max(now, 1e-9);
                const double eta = (config.drive.strain - sim.strain()) / std::max(rate, 1e-300);
                std::snprintf(line, sizeof line,
                              "\rstrain %.3f / %.3f (%.0f%%), step %lld / ~%.3g, %.3g strain/s, "
                              "ETA %s      ",
                              sim.strain(), config.drive.strain,
                              100.0 * sim.strain() / config.drive.strain, sim.steps(),
                              steps_estimate, rate, format_duration(eta).c_str());
            }
            std::cerr << line << std::flush;
        }
    }
    } catch (...) {
        if (!options.quiet) std::cerr << '\n';  // end the progress line before the error
        throw;
    }

    RunInfo info;
    info.started_at = started_at;
    info.wall_seconds = wall_before + elapsed();
    writer.finish(sim);  // frames first: the manifest lists them too
    write_run_outputs(partial.string(), sim, info);
    fs::remove(partial / "checkpoint.bin");
    fs::rename(partial, out);
    if (!options.quiet)
        std::cerr << "\ndone: " << out.string() << " (" << format_duration(info.wall_seconds)
                  << ")\n";
    return 0;
}

}  // namespace granular
