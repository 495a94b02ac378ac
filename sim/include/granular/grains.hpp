#pragma once
// Per-grain state as a structure of arrays.
//
// Velocity convention: `velocity` is the lab-frame velocity in x and z; in y
// it is the velocity relative to the affine dilation of the box
// (the full y velocity is v_y + (dLy/dt / Ly) y), as in Andersen's scaled
// coordinates. The shear flow itself is part of v_x: nothing but the
// Lees–Edwards boundary drives it.
#include "granular/vec3.hpp"

#include <cstddef>
#include <vector>

namespace granular {

struct Grains {
    std::vector<Vec3> position;
    std::vector<Vec3> velocity;
    std::vector<Vec3> spin;  // angular velocity
    std::vector<double> radius;
    std::vector<double> inv_mass;
    std::vector<double> inv_inertia;  // solid sphere: I = 2/5 m r^2
    double density = 1.0;

    std::size_t size() const { return radius.size(); }

    void add(const Vec3& x, double r) {
        const double mass = density * 4.0 / 3.0 * 3.14159265358979323846 * r * r * r;
        position.push_back(x);
        velocity.push_back(Vec3::Zero());
        spin.push_back(Vec3::Zero());
        radius.push_back(r);
        inv_mass.push_back(1.0 / mass);
        inv_inertia.push_back(1.0 / (0.4 * mass * r * r));
    }

    double mass(std::size_t i) const { return 1.0 / inv_mass[i]; }

    // Renumber: grain k becomes the old grain order[k].
    void reorder(const std::vector<int>& order) {
        auto permute = [&order](auto& v) {
            auto old = v;
            for (std::size_t k = 0; k < order.size(); ++k) v[k] = old[order[k]];
        };
        permute(position);
        permute(velocity);
        permute(spin);
        permute(radius);
        permute(inv_mass);
        permute(inv_inertia);
    }
    double solid_volume() const;
    double total_mass() const;
};

}  // namespace granular
