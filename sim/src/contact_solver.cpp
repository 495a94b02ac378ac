#include "granular/contact_solver.hpp"

#include <algorithm>
#include <cmath>

namespace granular {

void ContactSolver::build(const ShearedCell& cell, const Grains& grains,
                          const std::vector<CandidatePair>& pairs, const FrictionField& friction,
                          double dt, double overlap_correction,
                          const std::vector<WarmStartEntry>& previous) {
    rows_.clear();
    rows_.reserve(pairs.size());
    std::size_t p = 0;  // cursor into `previous` (same sort order as `pairs`)
    for (const CandidatePair& pair : pairs) {
        const int i = pair.i, j = pair.j;
        ContactRow c;
        c.i = i;
        c.j = j;
        c.image = pair.image;
        const Vec3 d = cell.branch(grains.position[i], grains.position[j], pair.image);
        const double dist = d.norm();
        c.normal = d / dist;
        c.branch_y = d.y();
        c.image_vx = pair.image.ky * cell.v_shear;
        c.radius_i = grains.radius[i];
        c.radius_j = grains.radius[j];
        c.inv_mass_i = grains.inv_mass[i];
        c.inv_mass_j = grains.inv_mass[j];
        c.spin_gain_i = c.radius_i * grains.inv_inertia[i];
        c.spin_gain_j = c.radius_j * grains.inv_inertia[j];
        c.a_normal = c.inv_mass_i + c.inv_mass_j;
        c.a_tangential = c.a_normal + c.radius_i * c.spin_gain_i + c.radius_j * c.spin_gain_j;
        c.gap = dist - c.radius_i - c.radius_j;
        // An open gap may close within the step and no further; an overlap
        // (drift) is removed only in part per step, so that the correction
        // does not inject a burst of kinetic energy.
        const double gap_target = c.gap >= 0.0 ? c.gap : overlap_correction * c.gap;
        c.gap_rate = gap_target / dt;
        // Friction from the contact point: on the line of centres, halfway
        // across the gap, measured from j's image.
        const double point_y = grains.position[j].y() + pair.image.ky * cell.Ly +
                               (c.radius_j + 0.5 * c.gap) * c.normal.y();
        c.law = ContactLaw{1.0 / c.a_normal, 1.0 / c.a_tangential, friction.at(point_y, cell.Ly)};
        c.impulse = Vec3::Zero();
        while (p < previous.size() &&
               contact_key_less(previous[p].i, previous[p].j, previous[p].image, i, j, pair.image))
            ++p;
        if (p < previous.size() && previous[p].i == i && previous[p].j == j &&
            previous[p].image == pair.image)
            c.impulse = previous[p].impulse;
        rows_.push_back(c);
    }
}

void ContactSolver::sweep_range(int begin, int end, int step, ShearedCell& cell, Grains& grains,
                                double box_gain, double& sum_change, double& sum_impulse) {
    Vec3* v = grains.velocity.data();
    Vec3* w = grains.spin.data();
    const double inv_Ly = 1.0 / cell.Ly;
    for (int k = begin; k != end; k += step) {
        ContactRow& c = rows_[k];
        const Vec3& n = c.normal;
        // Relative velocity of the contact points (i minus j's image), with the
        // image's Lees–Edwards velocity and the affine dilation of the box.
        Vec3 u = v[c.i] - v[c.j];
        u.x() -= c.image_vx;
        u.y() += cell.Ly_rate * inv_Ly * c.branch_y;
        u -= (c.radius_i * w[c.i] + c.radius_j * w[c.j]).cross(n);
        const Vec3 u_free = u - ContactLaw::delassus_times(c.a_normal, c.a_tangential, n, c.impulse);
        const Vec3 r_new = c.law.solve(u_free, n, c.gap_rate);
        const Vec3 dr = r_new - c.impulse;
        c.impulse = r_new;
        v[c.i] += c.inv_mass_i * dr;
        v[c.j] -= c.inv_mass_j * dr;
        const Vec3 torque_dir = n.cross(dr);
        w[c.i] -= c.spin_gain_i * torque_dir;
        w[c.j] -= c.spin_gain_j * torque_dir;
        cell.Ly_rate += box_gain * dr.y() * c.branch_y;
        sum_change += std::abs(dr.x()) + std::abs(dr.y()) + std::abs(dr.z());
        sum_impulse += std::abs(r_new.x()) + std::abs(r_new.y()) + std::abs(r_new.z());
    }
}

SolveStats ContactSolver::solve(ShearedCell& cell, Grains& grains, const BarostatState& barostat,
                                double dt, double tolerance, int max_sweeps) {
    // Box: M dLy/dt changes by dt (A sigma_kin - p A) from the grains' y
    // fluctuations and the imposed stress, plus sum_c R_y b_y / Ly from the
    // contact impulses, which is the generalised force of a contact on Ly
    // (its relative velocity contains (dLy/dt / Ly) b_y e_y).
    const double area = cell.Lx * cell.Lz;
    double box_gain = 0.0;
    if (barostat.enabled) {
        double kinetic_yy = 0.0;
        for (std::size_t i = 0; i < grains.size(); ++i)
            kinetic_yy += grains.velocity[i].y() * grains.velocity[i].y() / grains.inv_mass[i];
        cell.Ly_rate += dt * (kinetic_yy / cell.Ly - barostat.target_pressure * area) / barostat.mass;
        box_gain = 1.0 / (cell.Ly * barostat.mass);
    }
    // Warm start: apply last step's impulses before sweeping.
    for (const ContactRow& c : rows_) {
        if (c.impulse.isZero(0.0)) continue;
        grains.velocity[c.i] += c.inv_mass_i * c.impulse;
        grains.velocity[c.j] -= c.inv_mass_j * c.impulse;
        const Vec3 torque_dir = c.normal.cross(c.impulse);
        grains.spin[c.i] -= c.spin_gain_i * torque_dir;
        grains.spin[c.j] -= c.spin_gain_j * torque_dir;
        cell.Ly_rate += box_gain * c.impulse.y() * c.branch_y;
    }
    SolveStats stats;
    const int n = static_cast<int>(rows_.size());
    if (n == 0) {
        stats.converged = true;
        return stats;
    }
    for (int s = 0; s < max_sweeps; ++s) {
        double sum_change = 0.0, sum_impulse = 0.0;
        // Alternate the direction so that no contact is always updated first.
        if (s % 2 == 0) sweep_range(0, n, 1, cell, grains, box_gain, sum_change, sum_impulse);
        else sweep_range(n - 1, -1, -1, cell, grains, box_gain, sum_change, sum_impulse);
        stats.sweeps = s + 1;
        stats.residual = sum_impulse > 0.0 ? sum_change / sum_impulse : 0.0;
        if (stats.residual < tolerance) {
            stats.converged = true;
            break;
        }
    }
    return stats;
}

void ContactSolver::export_warm_start(std::vector<WarmStartEntry>& out) const {
    out.clear();
    for (const ContactRow& c : rows_)
        if (!c.impulse.isZero(0.0)) out.push_back({c.i, c.j, c.image, c.impulse});
}

int ContactSolver::active_contacts() const {
    int count = 0;
    for (const ContactRow& c : rows_) count += c.impulse.isZero(0.0) ? 0 : 1;
    return count;
}

double ContactSolver::max_overlap() const {
    double m = 0.0;
    for (const ContactRow& c : rows_) m = std::max(m, -c.gap);
    return m;
}

}  // namespace granular
