#pragma once
// A whole run: output folder discipline (DIR.partial renamed to DIR when
// complete), checkpoints, --resume, progress on stderr.
#include "granular/config.hpp"

#include <atomic>
#include <string>

namespace granular {

struct RunOptions {
    std::string out_dir;
    bool resume = false;
    bool quiet = false;
    // Set asynchronously (signal handler): checkpoint at the next safe point
    // and stop.
    const std::atomic<bool>* stop_requested = nullptr;
};

// Returns the process exit status: 0 complete, 3 stopped on request (state
// checkpointed, resumable). Throws ConfigError / std::runtime_error on
// problems that the caller reports as one line.
int run_simulation(const Config& config, const RunOptions& options);

}  // namespace granular
