#pragma once
// Initial state: a random non-overlapping gas in a box stretched along y, to
// be compressed by the barostat before shearing.
#include "granular/config.hpp"
#include "granular/grains.hpp"
#include "granular/sheared_cell.hpp"

namespace granular {

struct InitialState {
    Grains grains;
    ShearedCell cell;
};

// Radii uniform in [radius_min, radius_max]; Lx and Lz follow from the aspect
// ratio at an assumed final solid fraction of 0.6, and Ly starts longer so
// the gas is dilute (solid fraction `gas_fraction`).
InitialState random_gas(const Config& config, double gas_fraction = 0.3);

}  // namespace granular
