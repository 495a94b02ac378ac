#include "granular/barostat.hpp"

namespace granular {

double box_free_update(ShearedCell& cell, const Grains& grains, const BarostatState& barostat,
                       double dt) {
    if (!barostat.enabled) return 0.0;
    const double area = cell.Lx * cell.Lz;
    double kinetic_yy = 0.0;
    for (std::size_t i = 0; i < grains.size(); ++i)
        kinetic_yy += grains.velocity[i].y() * grains.velocity[i].y() / grains.inv_mass[i];
    cell.Ly_rate += dt * (kinetic_yy / cell.Ly - barostat.target_pressure * area) / barostat.mass;
    return 1.0 / (cell.Ly * barostat.mass);
}

}  // namespace granular
