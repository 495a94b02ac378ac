#include "granular/preparation.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <unordered_map>

namespace granular {

double Grains::solid_volume() const {
    double v = 0.0;
    for (double r : radius) v += 4.0 / 3.0 * 3.14159265358979323846 * r * r * r;
    return v;
}

double Grains::total_mass() const {
    double m = 0.0;
    for (double im : inv_mass) m += 1.0 / im;
    return m;
}

InitialState random_gas(const Config& config, double gas_fraction) {
    const int n = config.grains.count;
    std::mt19937_64 rng(static_cast<uint64_t>(config.grains.seed) * 0x9E3779B97F4A7C15ull + 12345u);
    std::uniform_real_distribution<double> unit(0.0, 1.0);

    std::vector<double> radii(n);
    const double rmin = config.grains.radius_min, rmax = config.grains.radius_max;
    for (double& r : radii) r = rmin + (rmax - rmin) * unit(rng);
    // Largest first: random sequential addition succeeds more often.
    std::sort(radii.begin(), radii.end(), std::greater<double>());

    double solid = 0.0;
    for (double r : radii) solid += 4.0 / 3.0 * 3.14159265358979323846 * r * r * r;
    const auto& a = config.box.aspect;
    const double scale = std::cbrt(solid / 0.6 / (a[0] * a[1] * a[2]));

    InitialState s;
    s.cell.Lx = a[0] * scale;
    s.cell.Lz = a[2] * scale;
    s.cell.Ly = solid / gas_fraction / (s.cell.Lx * s.cell.Lz);
    s.grains.density = config.grains.density;

    // Hash grid of cell size 2 rmax: a new sphere only has to be tested
    // against the 27 neighbouring cells.
    const double h = 2.0 * rmax;
    const int nx = std::max(1, static_cast<int>(s.cell.Lx / h));
    const int ny = std::max(1, static_cast<int>(s.cell.Ly / h));
    const int nz = std::max(1, static_cast<int>(s.cell.Lz / h));
    const double hx = s.cell.Lx / nx, hy = s.cell.Ly / ny, hz = s.cell.Lz / nz;
    std::unordered_multimap<long long, int> grid;
    auto key = [&](int cx, int cy, int cz) {
        cx = (cx % nx + nx) % nx;
        cy = (cy % ny + ny) % ny;
        cz = (cz % nz + nz) % nz;
        return (static_cast<long long>(cx) * ny + cy) * nz + cz;
    };
    const long long max_attempts = 2000LL * n + 100000;
    long long attempts = 0;
    for (int i = 0; i < n; ++i) {
        const double r = radii[i];
        bool placed = false;
        while (!placed) {
            if (++attempts > max_attempts)
                throw ConfigError("could not place grains without overlap: box too small");
            const Vec3 x(unit(rng) * s.cell.Lx, unit(rng) * s.cell.Ly, unit(rng) * s.cell.Lz);
            const int cx = static_cast<int>(x.x() / hx), cy = static_cast<int>(x.y() / hy),
                      cz = static_cast<int>(x.z() / hz);
            bool free = true;
            for (int ox = -1; ox <= 1 && free; ++ox)
                for (int oy = -1; oy <= 1 && free; ++oy)
                    for (int oz = -1; oz <= 1 && free; ++oz) {
                        auto range = grid.equal_range(key(cx + ox, cy + oy, cz + oz));
                        for (auto it = range.first; it != range.second && free; ++it) {
                            const int j = it->second;
                            const ImageShift k = s.cell.nearest_image(x, s.grains.position[j]);
                            const double d = s.cell.branch(x, s.grains.position[j], k).norm();
                            if (d < r + s.grains.radius[j]) free = false;
                        }
                    }
            if (!free) continue;
            s.grains.add(x, r);
            grid.emplace(key(cx, cy, cz), i);
            placed = true;
        }
    }
    return s;
}

}  // namespace granular
