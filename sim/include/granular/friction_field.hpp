#pragma once
// Which Coulomb coefficient a contact gets: a property of where it sits, not
// of the contact law (contact_law.hpp), so that a two-material cell needs no
// second law.
#include <cmath>

namespace granular {

// Contact friction as a property of the contact point's height
// (two-material cells): mu_lower in [0, interface*Ly), mu_upper above.
struct FrictionField {
    double mu_lower = 0.0;
    double mu_upper = 0.0;
    double interface_fraction = 1.0;  // 1: one material everywhere
    double at(double y, double Ly) const {
        if (mu_lower == mu_upper) return mu_lower;  // one material: no division per row
        double s = y / Ly;
        s -= std::floor(s);
        return s < interface_fraction ? mu_lower : mu_upper;
    }
};

}  // namespace granular
