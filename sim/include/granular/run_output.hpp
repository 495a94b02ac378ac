#pragma once
// Files a run leaves in its output folder (see README: "Output folder").
#include "granular/simulation.hpp"

#include <string>
#include <vector>

namespace granular {

// The files every finished run holds besides manifest.json (and its frames).
extern const std::vector<std::string> kResultFiles;

struct RunInfo {
    std::string started_at;  // ISO 8601, UTC
    double wall_seconds = 0.0;
};

// Each file rendered in memory (what is written, byte for byte).
std::string timeseries_csv(const Simulation& sim);
std::string profile_csv(const Simulation& sim);
std::string snapshot_csv(const Simulation& sim);
std::string summary_json(const Simulation& sim, const RunInfo& info);

// timeseries.csv alone (checkpoints), checked for non-finite numbers first.
void write_timeseries_csv(const std::string& path, const Simulation& sim);

// The result files of a finished run into `dir` (which already holds
// config.toml and the frames): all rendered and checked first
// (NonFiniteOutput: nothing is written), then written, manifest.json last.
// The manifest lists every file of the folder (frames too) with its size in
// bytes: a folder is complete exactly when its files match that list
// (pipeline/run/cache.py). The streamed frame files are not part of the check.
void write_run_outputs(const std::string& dir, const Simulation& sim, const RunInfo& info);

// Version strings baked in at build time.
std::string simulator_version();  // semantic version (part of the run hash)
std::string git_describe();
std::string build_description();  // compiler and build type

}  // namespace granular
