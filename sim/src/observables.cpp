#include "granular/observables.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace granular {
namespace {

constexpr double kPi = 3.14159265358979323846;

int layer_of(double y, double Ly, int layers) {
    int l = static_cast<int>(std::floor(y / Ly * layers));
    l %= layers;
    return l < 0 ? l + layers : l;
}

}  // namespace

std::vector<double> layer_mean_vx(const Grains& grains, const ShearedCell& cell, int layers) {
    std::vector<double> sum(layers, 0.0), mass(layers, 0.0);
    for (std::size_t i = 0; i < grains.size(); ++i) {
        const int l = layer_of(grains.position[i].y(), cell.Ly, layers);
        const double m = 1.0 / grains.inv_mass[i];
        sum[l] += m * grains.velocity[i].x();
        mass[l] += m;
    }
    for (int l = 0; l < layers; ++l) sum[l] = mass[l] > 0.0 ? sum[l] / mass[l] : 0.0;
    return sum;
}

Mat3 stress_tensor(const ContactSolver& solver, const Grains& grains, const ShearedCell& cell,
                   double dt, const std::vector<double>& streaming_vx) {
    Mat3 s = Mat3::Zero();
    for (const ContactRow& c : solver.rows()) {
        if (c.impulse.isZero(0.0)) continue;
        const Vec3 b = c.normal * (c.gap + grains.radius[c.i] + grains.radius[c.j]);
        s.noalias() += b * c.impulse.transpose();
    }
    s /= dt;
    const int layers = static_cast<int>(streaming_vx.size());
    for (std::size_t i = 0; i < grains.size(); ++i) {
        Vec3 dv = grains.velocity[i];
        dv.x() -= streaming_vx[layer_of(grains.position[i].y(), cell.Ly, layers)];
        s.noalias() += (1.0 / grains.inv_mass[i]) * dv * dv.transpose();
    }
    return s / cell.volume();
}

double sphere_slab_volume(double r, double a, double b) {
    const double lo = std::max(a, -r), hi = std::min(b, r);
    if (hi <= lo) return 0.0;
    auto F = [r](double h) { return r * r * h - h * h * h / 3.0; };
    return kPi * (F(hi) - F(lo));
}

LayerProfile::LayerProfile(int layers) : layers_(layers), data_(5 * layers, 0.0) {}

void LayerProfile::accumulate(const Grains& grains, const ShearedCell& cell,
                              const ContactSolver& solver, double dt,
                              const std::vector<double>& streaming_vx, double weight) {
    const double h = cell.Ly / layers_;
    const double layer_volume = cell.Lx * h * cell.Lz;
    const double inv_vshear = cell.v_shear != 0.0 ? 1.0 / cell.v_shear : 0.0;
    double* d = data_.data();
    for (std::size_t i = 0; i < grains.size(); ++i) {
        const Vec3& x = grains.position[i];
        const double m = 1.0 / grains.inv_mass[i];
        const int l = layer_of(x.y(), cell.Ly, layers_);
        d[5 * l + 0] += weight * m * grains.velocity[i].x() * inv_vshear;
        d[5 * l + 1] += weight * m;
        // Exact sphere–slab volumes, over the layers the sphere reaches
        // (periodic in y).
        const double r = grains.radius[i];
        const int first = static_cast<int>(std::floor((x.y() - r) / h));
        const int last = static_cast<int>(std::floor((x.y() + r) / h));
        for (int q = first; q <= last; ++q) {
            const double vol = sphere_slab_volume(r, q * h - x.y(), (q + 1) * h - x.y());
            const int lq = ((q % layers_) + layers_) % layers_;
            d[5 * lq + 2] += weight * vol / layer_volume;
        }
        // Kinetic stress into the grain's own layer.
        Vec3 dv = grains.velocity[i];
        dv.x() -= streaming_vx[layer_of(x.y(), cell.Ly, static_cast<int>(streaming_vx.size()))];
        d[5 * l + 3] += weight * m * dv.x() * dv.y() / layer_volume;
        d[5 * l + 4] += weight * m * dv.y() * dv.y() / layer_volume;
    }
    // Contact stress: each branch vector's b (x) f is shared among the layers
    // it crosses in proportion to the length of branch inside each layer.
    for (const ContactRow& c : solver.rows()) {
        if (c.impulse.isZero(0.0)) continue;
        const double len = c.gap + grains.radius[c.i] + grains.radius[c.j];
        const Vec3 b = c.normal * len;
        const double sxy = b.y() * c.impulse.x() / dt / layer_volume;
        const double syy = b.y() * c.impulse.y() / dt / layer_volume;
        const double y_i = grains.position[c.i].y();
        const double y0 = y_i - b.y(), y1 = y_i;  // from j's image to i
        const double lo = std::min(y0, y1), hi = std::max(y0, y1);
        const double span = hi - lo;
        if (span < 1e-12 * h) {
            const int l = layer_of(lo, cell.Ly, layers_);
            d[5 * l + 3] += weight * sxy;
            d[5 * l + 4] += weight * syy;
            continue;
        }
        const int first = static_cast<int>(std::floor(lo / h));
        const int last = static_cast<int>(std::floor(hi / h));
        for (int q = first; q <= last; ++q) {
            const double part = (std::min(hi, (q + 1) * h) - std::max(lo, q * h)) / span;
            if (part <= 0.0) continue;
            const int lq = ((q % layers_) + layers_) % layers_;
            d[5 * lq + 3] += weight * part * sxy;
            d[5 * lq + 4] += weight * part * syy;
        }
    }
    weight_ += weight;
}

std::vector<LayerProfile::Row> LayerProfile::rows(double target_pressure) const {
    std::vector<Row> out(layers_);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    std::vector<double> u(layers_, nan);
    for (int l = 0; l < layers_; ++l)
        if (data_[5 * l + 1] > 0.0) u[l] = data_[5 * l + 0] / data_[5 * l + 1];
    const double ds = 1.0 / layers_;
    for (int l = 0; l < layers_; ++l) {
        Row& r = out[l];
        r.y_frac = (l + 0.5) * ds;
        r.vx_over_vshear = u[l];
        // Periodic central difference of v_x/v_shear in y/Ly; across y = Ly the
        // image moves one v_shear faster. Local gamma_dot = (1/2) dv_x/dy and
        // global gamma_dot = v_shear/(2 Ly), so the ratio is d(u)/d(y/Ly).
        const int up = (l + 1) % layers_, down = (l + layers_ - 1) % layers_;
        const double u_up = u[up] + (l + 1 == layers_ ? 1.0 : 0.0);
        const double u_down = u[down] - (l == 0 ? 1.0 : 0.0);
        r.shear_rate_ratio = layers_ >= 3 ? (u_up - u_down) / (2.0 * ds) : nan;
        r.phi = weight_ > 0.0 ? data_[5 * l + 2] / weight_ : nan;
        const double syy = weight_ > 0.0 ? data_[5 * l + 4] / weight_ : nan;
        r.tau = weight_ > 0.0 && syy != 0.0 ? -(data_[5 * l + 3] / weight_) / syy : nan;
        r.syy = syy / target_pressure;
    }
    return out;
}

MeanWithError block_average(const std::vector<double>& samples, int min_blocks) {
    MeanWithError r;
    const std::size_t n = samples.size();
    if (n == 0) {
        r.mean = r.err = std::numeric_limits<double>::quiet_NaN();
        return r;
    }
    double sum = 0.0;
    for (double s : samples) sum += s;
    r.mean = sum / static_cast<double>(n);
    std::vector<double> level(samples);
    double best = 0.0;
    while (level.size() >= static_cast<std::size_t>(std::max(min_blocks, 2))) {
        const std::size_t m = level.size();
        double var = 0.0, mean = 0.0;
        for (double x : level) mean += x;
        mean /= static_cast<double>(m);
        for (double x : level) var += (x - mean) * (x - mean);
        var /= static_cast<double>(m - 1);
        best = std::max(best, std::sqrt(var / static_cast<double>(m)));
        std::vector<double> next(m / 2);
        for (std::size_t k = 0; k < m / 2; ++k) next[k] = 0.5 * (level[2 * k] + level[2 * k + 1]);
        level.swap(next);
    }
    if (n < static_cast<std::size_t>(std::max(min_blocks, 2))) {
        // Too few samples for blocking: plain standard error (or NaN for one).
        if (n < 2) r.err = std::numeric_limits<double>::quiet_NaN();
        else {
            double var = 0.0;
            for (double x : samples) var += (x - r.mean) * (x - r.mean);
            r.err = std::sqrt(var / static_cast<double>(n - 1) / static_cast<double>(n));
        }
        return r;
    }
    r.err = best;
    return r;
}

}  // namespace granular
