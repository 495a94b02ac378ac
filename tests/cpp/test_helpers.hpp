#pragma once
// Shared set-ups for the simulator tests: tiny hand-made configurations.
#include "granular/config.hpp"
#include "granular/simulation.hpp"

#include <string>

namespace granular::testing {

// A minimal valid config; `extra` is appended TOML (e.g. "[numerics]\ndt = 0.01").
inline Config make_config(const std::string& extra = "", int count = 2, double friction = 0.5) {
    std::string text = "[grains]\ncount = " + std::to_string(count) +
                       "\nradius_min = 1.0\n[contact]\nfriction = " + std::to_string(friction) +
                       "\n[drive]\nshear_rate = 0.01\nstrain = 1.0\n" + extra;
    // Hand-made sets of a few grains: one profile layer (the default 40
    // layers need 320 grains, config_bounds.hpp).
    if (extra.find("[output]") == std::string::npos) text += "\n[output]\nlayers = 1\n";
    return parse_config(text, "test");
}

inline ShearedCell cube(double L) {
    ShearedCell c;
    c.Lx = c.Ly = c.Lz = L;
    return c;
}

// One step with a fixed box and no Lees–Edwards driving.
inline StepControl frozen_box() {
    StepControl s;
    s.shear = false;
    s.barostat = false;
    return s;
}

// The impulse stopping rule with a given tolerance and sweep limit.
inline StoppingCriterion impulse_rule(double tolerance, int max_sweeps) {
    StoppingCriterion stop;
    stop.rule = StoppingRule::Impulse;
    stop.impulse_tolerance = tolerance;
    stop.max_sweeps = max_sweeps;
    return stop;
}

}  // namespace granular::testing
