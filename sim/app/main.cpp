// granular-shear: command-line entry point. All physics lives in the library.
#include "granular/config.hpp"
#include "granular/run_driver.hpp"
#include "granular/run_output.hpp"
#include "granular/thread_policy.hpp"

#include <CLI/CLI.hpp>

#include <atomic>
#include <csignal>
#include <iostream>

namespace {

// The only process-wide state: a signal handler can do nothing else than
// set a flag, which the run loop polls to checkpoint and stop cleanly.
std::atomic<bool> g_stop_requested{false};

extern "C" void request_stop(int) { g_stop_requested.store(true); }

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"granular-shear: contact dynamics of rigid frictional spheres in a "
                 "Lees-Edwards shear cell at constant normal stress"};
    std::string config_path, out_dir;
    std::vector<std::string> overrides;
    bool resume = false, quiet = false, print_config = false;
    int threads = 0;
    app.add_option("--config", config_path, "run configuration (TOML)")->required();
    app.add_option("--out", out_dir, "output folder (written as DIR.partial, renamed when complete)");
    app.add_flag("--print-config", print_config,
                 "validate the config, print it fully resolved (every default) and exit");
    app.add_option("--set", overrides, "override one key: section.key=value (TOML value)");
    app.add_flag("--resume", resume, "continue an interrupted run from DIR.partial/checkpoint.bin");
    app.add_flag("--quiet", quiet, "no progress line on stderr");
    app.add_option("--threads", threads,
                   "threads of the contact solve (same as numerics.threads; results do not "
                   "depend on it)")
        ->check(CLI::Range(1, 1024));
    app.set_version_flag("--version", "granular-shear " + granular::simulator_version() + " (" +
                                          granular::git_describe() + ", " +
                                          granular::build_description() + ")");
    try {
        app.parse(argc, argv);
    } catch (const CLI::Success& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        std::cerr << "granular-shear: " << e.what() << " (see --help)\n";
        return 2;
    }

    granular::Config config;
    try {
        if (threads > 0) overrides.push_back("numerics.threads=" + std::to_string(threads));
        config = granular::load_config_file(config_path, overrides);
    } catch (const granular::ConfigError& e) {
        std::cerr << "granular-shear: " << e.what() << '\n';
        return 2;
    }

    if (print_config) {
        std::cout << granular::resolved_toml(config) << granular::work_estimate_line(config);
        return 0;
    }
    if (config.numerics.threads > 1) granular::reexec_with_spinning_threads(argv);
    if (out_dir.empty()) {
        std::cerr << "granular-shear: --out is required (see --help)\n";
        return 2;
    }

    std::signal(SIGINT, request_stop);
    std::signal(SIGTERM, request_stop);
    granular::RunOptions options;
    options.out_dir = out_dir;
    options.resume = resume;
    options.quiet = quiet;
    options.stop_requested = &g_stop_requested;
    try {
        return granular::run_simulation(config, options);
    } catch (const granular::ConfigError& e) {
        std::cerr << "granular-shear: " << e.what() << '\n';
        return 2;
    } catch (const std::exception& e) {
        std::cerr << "granular-shear: " << e.what() << '\n';
        return 1;
    }
}
