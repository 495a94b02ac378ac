#pragma once
// How far a step's impulses are from solving the contact problem, measured
// in velocity space.
//
// For one contact with impulse R and relative velocity u (every impulse
// applied), the exact local solve gives R' = law.update(R, u, n, gap_rate)
// (contact_law.hpp). R is a solution of the Signorini–Coulomb conditions at
// this contact exactly when R' = R, and
//     r = W (R' - R)
// is the velocity change the local solve would still make: the natural-map
// residual of the frictional contact problem in the contact's own metric
// (the diagonal block W of the Delassus operator). Its parts are physical:
//  - pushing contact:  r_n = -(u_n + gap_rate), the approach velocity that
//    is left (penetration per step = dt |r_n|);
//  - opening contact:  r_n = -a_n R_n, the velocity an unwarranted impulse
//    still gives;
//  - sticking contact: r_t = -u_t, the slip that should not be there;
//  - sliding contact:  the mismatch between the slip direction and the
//    friction force, plus any excess of |R_t| over mu R_n.
// Unlike a per-sweep change of the impulses, r does not see impulse drift
// that moves no grain (the force indeterminacy of rigid frictional
// packings), and it has the units of a velocity, so one tolerance in units
// of gamma_dot d means the same at every shear rate.
#include "granular/vec3.hpp"

#include <algorithm>
#include <cmath>

namespace granular {

// |W dr| for a correction dr of one contact: W = a_n n n^T + a_t (1 - n n^T).
inline double velocity_of_correction(const Vec3& dr, const Vec3& normal, double inv_a_normal,
                                     double inv_a_tangential) {
    const double dr_n = dr.dot(normal);
    const double dr_t2 = std::max(0.0, dr.squaredNorm() - dr_n * dr_n);
    return std::sqrt(dr_n * dr_n / (inv_a_normal * inv_a_normal) +
                     dr_t2 / (inv_a_tangential * inv_a_tangential));
}

// The residual over the contacts of a step: rms and max of |r| over the
// contacts that carry an impulse or would be given one (rows that stay open
// have r = 0 and do not dilute the rms).
struct ContactResidual {
    double sum_squares = 0.0;
    double max = 0.0;
    long long contacts = 0;

    void add(double r, bool active) {
        if (!active) return;
        sum_squares += r * r;
        max = std::max(max, r);
        ++contacts;
    }
    void add(const ContactResidual& o) {
        sum_squares += o.sum_squares;
        max = std::max(max, o.max);
        contacts += o.contacts;
    }
    double rms() const { return contacts > 0 ? std::sqrt(sum_squares / contacts) : 0.0; }
};

// How the final residuals of many steps are distributed: a histogram of
// log10 of each step's rms and max, in bins kBinWidth wide from 10^kLogMin
// (values outside the range go to the first and last bin).
struct ResidualHistogram {
    static constexpr double kLogMin = -8.0, kBinWidth = 0.25;
    static constexpr int kBins = 48;  // up to 10^4
    long long rms[kBins] = {}, max[kBins] = {};

    static int bin(double value) {
        if (!(value > 0.0)) return 0;
        const double x = (std::log10(value) - kLogMin) / kBinWidth;
        if (!(x < kBins)) return kBins - 1;  // also +inf
        return std::clamp(static_cast<int>(std::floor(x)), 0, kBins - 1);
    }
    void add(double rms_value, double max_value) {
        ++rms[bin(rms_value)];
        ++max[bin(max_value)];
    }
    // The value below which the fraction q of the steps lies (upper bin edge).
    static double quantile(const long long (&counts)[kBins], double q) {
        long long total = 0;
        for (long long c : counts) total += c;
        if (total == 0) return 0.0;
        long long below = 0;
        int b = 0;
        for (; b < kBins - 1; ++b) {
            below += counts[b];
            if (static_cast<double>(below) >= q * static_cast<double>(total)) break;
        }
        return std::pow(10.0, kLogMin + kBinWidth * (b + 1));
    }
};

}  // namespace granular
