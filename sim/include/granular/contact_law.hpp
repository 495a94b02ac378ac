#pragma once
// The exact local problem of one sphere–sphere contact in contact dynamics.
//
// Unknown: the impulse R (3-vector, world frame) that grain j gives grain i
// during one time step. The relative contact velocity after the step is
// u = u_free + W R, and for two spheres the Delassus block W is diagonal in
// the contact frame (n, t1, t2): a normal impulse passes through both centres
// and makes no torque, and a tangential impulse changes the contact-point
// velocity by the same amount in every tangential direction. Hence
//     W = a_n n n^T + a_t (1 - n n^T),
//     a_n = 1/m_i + 1/m_j,   a_t = a_n + R_i^2/I_i + R_j^2/I_j.
// With W of that form, Signorini + Coulomb decouple into a closed form:
// the normal part alone fixes R_n, and the tangential part is either the
// sticking impulse or its projection onto the cone (exact, because the
// tangential block is isotropic, so the sliding direction is u_free,t).
#include "granular/vec3.hpp"

#include <cmath>

namespace granular {

struct ContactLaw {
    double inv_a_normal;      // 1 / a_n
    double inv_a_tangential;  // 1 / a_t
    double friction;          // Coulomb mu (static = dynamic)

    // gap_rate: gap / dt (gap before the step; a contact may push only if it
    // would close within the step).
    // Returns the impulse with normal part >= 0, |tangential| <= mu * normal,
    // and complementarity: zero impulse if the gap stays open.
    Vec3 solve(const Vec3& u_free, const Vec3& normal, double gap_rate) const {
        const double un_free = u_free.dot(normal);
        const double un_target = un_free + gap_rate;
        if (un_target >= 0.0) return Vec3::Zero();
        const double rn = -un_target * inv_a_normal;
        const Vec3 ut_free = u_free - un_free * normal;
        Vec3 rt = -inv_a_tangential * ut_free;
        const double rt_norm2 = rt.squaredNorm();
        const double limit = friction * rn;
        if (rt_norm2 > limit * limit) rt *= limit / std::sqrt(rt_norm2);
        return rn * normal + rt;
    }

    // W R for this contact (used to remove a contact's own old impulse).
    static Vec3 delassus_times(double a_normal, double a_tangential,
                               const Vec3& normal, const Vec3& impulse) {
        const double rn = impulse.dot(normal);
        return a_tangential * impulse + (a_normal - a_tangential) * rn * normal;
    }
};

}  // namespace granular
