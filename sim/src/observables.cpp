#include "granular/observables.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace granular {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Layer q of any integer, periodic in `layers`.
int wrap_layer(int q, int layers) {
    const int l = q % layers;
    return l < 0 ? l + layers : l;
}

int layer_of(double y, double Ly, int layers) {
    return wrap_layer(static_cast<int>(std::floor(y / Ly * layers)), layers);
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

LayerProfile::LayerProfile(int layers)
    : layers_(layers), data_(5 * layers + 2 + (5 * layers + 1), 0.0) {
    data_[header()] = 1.0;  // calls per block
}

int LayerProfile::closed_blocks() const {
    return static_cast<int>((data_.size() - header() - 2) / stride()) - 1;
}

void LayerProfile::close_block() {
    double* open = stretch(0);
    for (int k = 0; k < 5 * layers_; ++k) data_[k] += open[k];
    data_.insert(data_.end(), open, open + stride());
    std::fill(stretch(0), stretch(0) + stride(), 0.0);
    data_[header() + 1] = 0.0;
    if (closed_blocks() < kMaxBlocks) return;
    // Merge neighbouring pairs: half as many blocks, each twice as long.
    for (int b = 0; b < kMaxBlocks / 2; ++b) {
        const double* a = stretch(1 + 2 * b);
        const double* c = stretch(2 + 2 * b);
        double* out = stretch(1 + b);
        for (int k = 0; k < stride(); ++k) out[k] = a[k] + c[k];
    }
    data_.resize(header() + 2 + (1 + kMaxBlocks / 2) * stride());
    data_[header()] *= 2.0;
}

void LayerProfile::accumulate(const Grains& grains, const ShearedCell& cell,
                              const ContactSolver& solver, double dt,
                              const std::vector<double>& streaming_vx, double weight,
                              int threads) {
    const double h = cell.Ly / layers_;
    const double layer_volume = cell.Lx * h * cell.Lz;
    const double inv_vshear = cell.v_shear != 0.0 ? 1.0 / cell.v_shear : 0.0;
    double* d = stretch(0);
    contact_part_.assign(2 * layers_, 0.0);
    double* contact = contact_part_.data();
    auto add_grains = [&] {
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
                const int lq = wrap_layer(q, layers_);
                d[5 * lq + 2] += weight * vol / layer_volume;
            }
            // Kinetic stress into the grain's own layer.
            Vec3 dv = grains.velocity[i];
            dv.x() -=
                streaming_vx[layer_of(x.y(), cell.Ly, static_cast<int>(streaming_vx.size()))];
            d[5 * l + 3] += weight * m * dv.x() * dv.y() / layer_volume;
            d[5 * l + 4] += weight * m * dv.y() * dv.y() / layer_volume;
        }
    };
    // Contact stress: each branch vector's b (x) f is shared among the layers
    // it crosses in proportion to the length of branch inside each layer.
    auto add_contacts = [&] {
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
                contact[2 * l + 0] += weight * sxy;
                contact[2 * l + 1] += weight * syy;
                continue;
            }
            const int first = static_cast<int>(std::floor(lo / h));
            const int last = static_cast<int>(std::floor(hi / h));
            for (int q = first; q <= last; ++q) {
                const double part = (std::min(hi, (q + 1) * h) - std::max(lo, q * h)) / span;
                if (part <= 0.0) continue;
                const int lq = wrap_layer(q, layers_);
                contact[2 * lq + 0] += weight * part * sxy;
                contact[2 * lq + 1] += weight * part * syy;
            }
        }
    };
#pragma omp parallel sections num_threads(threads) if (threads > 1)
    {
#pragma omp section
        add_grains();
#pragma omp section
        add_contacts();
    }
    for (int l = 0; l < layers_; ++l) {
        d[5 * l + 3] += contact[2 * l + 0];
        d[5 * l + 4] += contact[2 * l + 1];
    }
    d[5 * layers_] += weight;
    weight_ += weight;
    data_[header() + 1] += 1.0;
    if (data_[header() + 1] >= data_[header()]) close_block();
}

namespace {

// Rows of one set of accumulators (5 per layer) of total weight `weight`.
std::vector<LayerProfile::Row> rows_of(const double* d, double weight, int layers,
                                       double target_pressure) {
    std::vector<LayerProfile::Row> out(layers);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    std::vector<double> u(layers, nan);
    for (int l = 0; l < layers; ++l)
        if (d[5 * l + 1] > 0.0) u[l] = d[5 * l + 0] / d[5 * l + 1];
    const double ds = 1.0 / layers;
    for (int l = 0; l < layers; ++l) {
        LayerProfile::Row& r = out[l];
        r.y_frac = (l + 0.5) * ds;
        r.vx_over_vshear = u[l];
        // Periodic central difference of v_x/v_shear in y/Ly; across y = Ly the
        // image moves one v_shear faster. Local gamma_dot = (1/2) dv_x/dy and
        // global gamma_dot = v_shear/(2 Ly), so the ratio is d(u)/d(y/Ly).
        const int up = (l + 1) % layers, down = (l + layers - 1) % layers;
        const double u_up = u[up] + (l + 1 == layers ? 1.0 : 0.0);
        const double u_down = u[down] - (l == 0 ? 1.0 : 0.0);
        r.shear_rate_ratio = layers >= 3 ? (u_up - u_down) / (2.0 * ds) : nan;
        r.phi = weight > 0.0 ? d[5 * l + 2] / weight : nan;
        const double syy = weight > 0.0 ? d[5 * l + 4] / weight : nan;
        r.tau = weight > 0.0 && syy != 0.0 ? -(d[5 * l + 3] / weight) / syy : nan;
        r.syy = syy / target_pressure;
    }
    return out;
}

}  // namespace

std::vector<LayerProfile::Row> LayerProfile::rows(double target_pressure) const {
    std::vector<double> total(data_.begin(), data_.begin() + 5 * layers_);
    const double* open = stretch(0);
    for (int k = 0; k < 5 * layers_; ++k) total[k] += open[k];
    return rows_of(total.data(), weight_, layers_, target_pressure);
}

std::vector<LayerProfile::Row> LayerProfile::row_errors(double target_pressure) const {
    const int n = closed_blocks();
    std::vector<std::vector<Row>> blocks;
    for (int b = 0; b < n; ++b) {
        const double* d = stretch(1 + b);
        blocks.push_back(rows_of(d, d[5 * layers_], layers_, target_pressure));
    }
    std::vector<Row> out(layers_);
    std::vector<double> series(n);
    auto error_of = [&](int l, double Row::*column) {
        for (int b = 0; b < n; ++b) series[b] = blocks[b][l].*column;
        return n >= 2 ? block_average(series).err : std::numeric_limits<double>::quiet_NaN();
    };
    for (int l = 0; l < layers_; ++l) {
        out[l].y_frac = 0.0;
        out[l].vx_over_vshear = error_of(l, &Row::vx_over_vshear);
        out[l].shear_rate_ratio = error_of(l, &Row::shear_rate_ratio);
        out[l].phi = error_of(l, &Row::phi);
        out[l].tau = error_of(l, &Row::tau);
        out[l].syy = error_of(l, &Row::syy);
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
