#pragma once
// Files a run leaves in its output folder (see README: "Output folder").
#include "granular/simulation.hpp"

#include <string>

namespace granular {

struct RunInfo {
    std::string started_at;  // ISO 8601, UTC
    double wall_seconds = 0.0;
};

void write_timeseries_csv(const std::string& path, const Simulation& sim);
void write_profile_csv(const std::string& path, const Simulation& sim);
void write_snapshot_csv(const std::string& path, const Simulation& sim);
void write_summary_json(const std::string& path, const Simulation& sim, const RunInfo& info);
void write_manifest_json(const std::string& path, const Simulation& sim, const RunInfo& info);

// Version strings baked in at build time.
std::string simulator_version();  // semantic version (part of the run hash)
std::string git_describe();
std::string build_description();  // compiler and build type

}  // namespace granular
