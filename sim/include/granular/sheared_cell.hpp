#pragma once
// The periodic box with Lees–Edwards images in y.
//
// The image of the box above (k_y = +1) is displaced by +shear_offset in x
// and moves with +v_shear in x; x and z are plainly periodic. An image of
// grain j is labelled by integers (k_x, k_y, k_z):
//     x_image = x_j + k_x Lx + k_y shear_offset,  y_image = y_j + k_y Ly,
//     z_image = z_j + k_z Lz,  v_image = v_j + k_y v_shear e_x.
// Ly is a dynamical degree of freedom (barostat); Lx and Lz are fixed.
#include "granular/vec3.hpp"

#include <array>
#include <cmath>

namespace granular {

struct ImageShift {
    int kx = 0, ky = 0, kz = 0;
    bool operator==(const ImageShift& o) const { return kx == o.kx && ky == o.ky && kz == o.kz; }
};

// How a grain's coordinates were wrapped back into the box in one step.
using WrapCount = std::array<int, 3>;

struct ShearedCell {
    double Lx = 1.0, Ly = 1.0, Lz = 1.0;
    double Ly_rate = 0.0;       // dLy/dt (barostat velocity)
    double shear_offset = 0.0;  // kept in [0, Lx)
    double v_shear = 0.0;       // velocity of the upper image relative to the box

    double volume() const { return Lx * Ly * Lz; }
    double dilation_rate() const { return Ly_rate / Ly; }

    Vec3 image_offset(const ImageShift& k) const {
        return Vec3(k.kx * Lx + k.ky * shear_offset, k.ky * Ly, k.kz * Lz);
    }

    // Nearest image of a separation x_i - x_j (valid when every box length
    // exceeds twice the interaction range).
    ImageShift nearest_image(const Vec3& xi, const Vec3& xj) const {
        ImageShift k;
        k.ky = nearest_integer((xi.y() - xj.y()) / Ly);
        const double dx = xi.x() - xj.x() - k.ky * shear_offset;
        k.kx = nearest_integer(dx / Lx);
        k.kz = nearest_integer((xi.z() - xj.z()) / Lz);
        return k;
    }

    // std::lround (halves away from zero), without its library call: it is
    // called three times per contact row and step (~3 % of a step, perf).
    // x - trunc(x) is exact, so this is lround for every |x| < 2^31.
    static int nearest_integer(double x) {
        const double whole = std::trunc(x);
        const double rounded =
            std::abs(x - whole) >= 0.5 ? whole + std::copysign(1.0, x) : whole;
        return static_cast<int>(rounded);
    }

    // Branch vector from the image k of j to i.
    Vec3 branch(const Vec3& xi, const Vec3& xj, const ImageShift& k) const {
        return xi - xj - image_offset(k);
    }

    // Bring a grain back into [0,L) in every direction. Crossing y = Ly moves it
    // to the bottom with x -= shear_offset and v_x -= v_shear (and the reverse),
    // so its position and velocity relative to its neighbours are unchanged.
    // A non-finite coordinate is left as it is (the loops below would never
    // end on one); Simulation::step refuses such a state before it moves
    // any grain, so this guard never changes a result.
    WrapCount wrap(Vec3& x, Vec3& v) const {
        WrapCount w{0, 0, 0};
        if (!std::isfinite(x.x()) || !std::isfinite(x.y()) || !std::isfinite(x.z())) return w;
        while (x.y() >= Ly) { x.y() -= Ly; x.x() -= shear_offset; v.x() -= v_shear; --w[1]; }
        while (x.y() < 0.0) { x.y() += Ly; x.x() += shear_offset; v.x() += v_shear; ++w[1]; }
        const double fx = std::floor(x.x() / Lx);
        if (fx != 0.0) { x.x() -= fx * Lx; w[0] -= static_cast<int>(fx); }
        if (x.x() >= Lx) { x.x() -= Lx; --w[0]; }  // rounding at the edge
        const double fz = std::floor(x.z() / Lz);
        if (fz != 0.0) { x.z() -= fz * Lz; w[2] -= static_cast<int>(fz); }
        if (x.z() >= Lz) { x.z() -= Lz; --w[2]; }
        return w;
    }

    // Advance the Lees–Edwards offset, keeping it in [0, Lx). Returns how many
    // times Lx was subtracted (image labels with k_y != 0 shift by k_y per wrap).
    int advance_offset(double dt) {
        shear_offset += v_shear * dt;
        const double f = std::floor(shear_offset / Lx);
        shear_offset -= f * Lx;
        return static_cast<int>(f);
    }
};

// ShearedCell::nearest_image() for many pairs in one box: the box's three
// divisions per pair become multiplications by inverses made once (they
// were a third of the cost of making a contact row). The same images, bit
// for bit (see nearest_integer_of()).
struct NearestImage {
    explicit NearestImage(const ShearedCell& cell)
        : cell_(cell), inverse_{1.0 / cell.Lx, 1.0 / cell.Ly, 1.0 / cell.Lz} {}
    ImageShift operator()(const Vec3& xi, const Vec3& xj) const {
        ImageShift k;
        k.ky = nearest_integer_of(xi.y() - xj.y(), inverse_[1], cell_.Ly);
        const double dx = xi.x() - xj.x() - k.ky * cell_.shear_offset;
        k.kx = nearest_integer_of(dx, inverse_[0], cell_.Lx);
        k.kz = nearest_integer_of(xi.z() - xj.z(), inverse_[2], cell_.Lz);
        return k;
    }

private:
    // nearest_integer(d / L) from d * (1 / L): the two quotients differ by
    // a few ulps at most, so they round to the same integer unless they lie
    // that close to a half-integer, where d / L itself is taken.
    static int nearest_integer_of(double d, double inverse_L, double L) {
        const double q = d * inverse_L;
        if (std::abs(std::abs(q - std::trunc(q)) - 0.5) < kHalfIntegerGuard)
            return ShearedCell::nearest_integer(d / L);
        return ShearedCell::nearest_integer(q);
    }
    // Far wider than the few ulps by which the two quotients can differ
    // (|q| < 2^20 here), and still almost never hit.
    static constexpr double kHalfIntegerGuard = 1e-9;

    const ShearedCell& cell_;
    double inverse_[3];
};

}  // namespace granular
