#include "granular/row_blocks.hpp"

#include "granular/contact_solver.hpp"

#include <algorithm>
#include <stdexcept>

#if defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>
#define GRANULAR_ROW_BLOCKS 1
#else
#define GRANULAR_ROW_BLOCKS 0
#endif

namespace granular {

void SweepSums::add(const SweepSums& o) {
    d_syy += o.d_syy;
    d_sxy += o.d_sxy;
    abs_change += o.abs_change;
    abs_impulse += o.abs_impulse;
    max_violation = std::max(max_violation, o.max_violation);
    change_norm2 += o.change_norm2;
}

bool RowBlocks::available() { return GRANULAR_ROW_BLOCKS != 0; }

void RowBlocks::build(const std::vector<ContactRow>& rows, const std::vector<GrainLever>& lever,
                      const SweepSchedule& schedule) {
    blocks_.clear();
    block_lanes_.clear();
    block_first_row_.clear();
    strip_block_begin_.assign(schedule.strips + 1, 0);
    partial_rows_ = 0;
    for (int s = 0; s < schedule.strips; ++s) {
        strip_block_begin_[s] = static_cast<int>(blocks_.size());
        int k = schedule.begin(s);
        const int end = schedule.end(s);
        while (k < end) {
            // Take the next rows while their grains are new to the block.
            int lanes = 0;
            int32_t seen[2 * kBlockLanes];
            while (k + lanes < end && lanes < kBlockLanes) {
                const ContactRow& c = rows[k + lanes];
                const int32_t* last = seen + 2 * lanes;
                const int32_t* begin = seen;
                if (std::find(begin, last, c.i) != last || std::find(begin, last, c.j) != last)
                    break;
                seen[2 * lanes] = c.i;
                seen[2 * lanes + 1] = c.j;
                ++lanes;
            }
            Block b{};
            for (int l = 0; l < kBlockLanes; ++l) {
                if (l >= lanes) {
                    // An empty lane: it reads the grains of lane 0, solves
                    // to a zero impulse (1/a = 0, no impulse, gap far open)
                    // and is never written back.
                    b.i[l] = b.i[0];
                    b.j[l] = b.j[0];
                    b.gap[l] = 1e300;
                    continue;
                }
                const ContactRow& c = rows[k + l];
                const GrainLever& gi = lever[c.i];
                const GrainLever& gj = lever[c.j];
                b.nx[l] = c.normal.x();
                b.ny[l] = c.normal.y();
                b.nz[l] = c.normal.z();
                b.branch_y[l] = c.branch_y;
                b.image_vx[l] = c.image_vx;
                b.inv_a_normal[l] = c.law.inv_a_normal;
                b.inv_a_tangential[l] = c.law.inv_a_tangential;
                b.friction[l] = c.law.friction;
                b.gap_rate[l] = c.gap_rate;
                b.gap[l] = c.gap;
                b.radius_i[l] = gi.radius;
                b.radius_j[l] = gj.radius;
                b.inv_mass_i[l] = gi.inv_mass;
                b.inv_mass_j[l] = gj.inv_mass;
                b.spin_gain_i[l] = gi.spin_gain;
                b.spin_gain_j[l] = gj.spin_gain;
                b.i[l] = c.i;
                b.j[l] = c.j;
            }
            blocks_.push_back(b);
            block_lanes_.push_back(lanes);
            block_first_row_.push_back(k);
            if (lanes < kBlockLanes) partial_rows_ += lanes;
            k += lanes;
        }
    }
    strip_block_begin_[schedule.strips] = static_cast<int>(blocks_.size());
}

void RowBlocks::load_impulses(const std::vector<ContactRow>& rows) {
    for (std::size_t b = 0; b < blocks_.size(); ++b)
        for (int l = 0; l < block_lanes_[b]; ++l) {
            const Vec3& r = rows[block_first_row_[b] + l].impulse;
            blocks_[b].rx[l] = r.x();
            blocks_[b].ry[l] = r.y();
            blocks_[b].rz[l] = r.z();
        }
}

void RowBlocks::store_impulses(std::vector<ContactRow>& rows) const {
    for (std::size_t b = 0; b < blocks_.size(); ++b)
        for (int l = 0; l < block_lanes_[b]; ++l)
            rows[block_first_row_[b] + l].impulse =
                Vec3(blocks_[b].rx[l], blocks_[b].ry[l], blocks_[b].rz[l]);
}

void RowBlocks::reset_directions() { directions_.assign(blocks_.size(), BlockDirection{}); }

SweepSums RowBlocks::sweep(int strip, bool forward, bool conjugate, bool track_overlap,
                           const SweepInputs& in, Grains& grains) {
    const int b = strip_block_begin_[strip], e = strip_block_begin_[strip + 1];
    const int first = forward ? b : e - 1, stop = forward ? e : b - 1, step = forward ? 1 : -1;
    if (conjugate)
        return track_overlap ? sweep_blocks<true, true>(first, stop, step, in, grains)
                             : sweep_blocks<true, false>(first, stop, step, in, grains);
    return track_overlap ? sweep_blocks<false, true>(first, stop, step, in, grains)
                         : sweep_blocks<false, false>(first, stop, step, in, grains);
}

#if GRANULAR_ROW_BLOCKS

namespace {

using V = __m256d;

struct V3 {
    V x, y, z;
};

inline V3 load3(const double* x, const double* y, const double* z) {
    return {_mm256_load_pd(x), _mm256_load_pd(y), _mm256_load_pd(z)};
}

inline void store3(double* x, double* y, double* z, const V3& a) {
    _mm256_store_pd(x, a.x);
    _mm256_store_pd(y, a.y);
    _mm256_store_pd(z, a.z);
}

inline V dot(const V3& a, const V3& b) {
    return _mm256_fmadd_pd(a.x, b.x, _mm256_fmadd_pd(a.y, b.y, _mm256_mul_pd(a.z, b.z)));
}

inline V3 cross(const V3& a, const V3& b) {
    return {_mm256_fmsub_pd(a.y, b.z, _mm256_mul_pd(a.z, b.y)),
            _mm256_fmsub_pd(a.z, b.x, _mm256_mul_pd(a.x, b.z)),
            _mm256_fmsub_pd(a.x, b.y, _mm256_mul_pd(a.y, b.x))};
}

// a + s b, a - s b (s per lane)
inline V3 add_scaled(const V3& a, V s, const V3& b) {
    return {_mm256_fmadd_pd(s, b.x, a.x), _mm256_fmadd_pd(s, b.y, a.y),
            _mm256_fmadd_pd(s, b.z, a.z)};
}
inline V3 sub_scaled(const V3& a, V s, const V3& b) {
    return {_mm256_fnmadd_pd(s, b.x, a.x), _mm256_fnmadd_pd(s, b.y, a.y),
            _mm256_fnmadd_pd(s, b.z, a.z)};
}
inline V3 sub(const V3& a, const V3& b) {
    return {_mm256_sub_pd(a.x, b.x), _mm256_sub_pd(a.y, b.y), _mm256_sub_pd(a.z, b.z)};
}
inline V3 add(const V3& a, const V3& b) {
    return {_mm256_add_pd(a.x, b.x), _mm256_add_pd(a.y, b.y), _mm256_add_pd(a.z, b.z)};
}
inline V3 scale(const V3& a, V s) {
    return {_mm256_mul_pd(a.x, s), _mm256_mul_pd(a.y, s), _mm256_mul_pd(a.z, s)};
}
inline V abs_sum(const V3& a) {
    const V sign = _mm256_set1_pd(-0.0);
    return _mm256_add_pd(_mm256_add_pd(_mm256_andnot_pd(sign, a.x), _mm256_andnot_pd(sign, a.y)),
                         _mm256_andnot_pd(sign, a.z));
}

// Four grain vectors into lanes. Each is read as its (x, y) pair and its z,
// the same pieces the scatter below writes, so a load that follows a store
// of the same grain is served from the store buffer.
inline V3 gather(const Vec3* a, const int32_t* idx) {
    const double* p0 = a[idx[0]].data();
    const double* p1 = a[idx[1]].data();
    const double* p2 = a[idx[2]].data();
    const double* p3 = a[idx[3]].data();
    const V xy02 = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(p0)), _mm_loadu_pd(p2), 1);
    const V xy13 = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(p1)), _mm_loadu_pd(p3), 1);
    return {_mm256_unpacklo_pd(xy02, xy13), _mm256_unpackhi_pd(xy02, xy13),
            _mm256_set_pd(p3[2], p2[2], p1[2], p0[2])};
}

// The first `lanes` lanes back into the grain vectors.
inline void scatter(Vec3* a, const int32_t* idx, const V3& v, int lanes) {
    const V xy02 = _mm256_unpacklo_pd(v.x, v.y);  // x0 y0 x2 y2
    const V xy13 = _mm256_unpackhi_pd(v.x, v.y);  // x1 y1 x3 y3
    const __m128d z01 = _mm256_castpd256_pd128(v.z);
    double* p0 = a[idx[0]].data();
    _mm_storeu_pd(p0, _mm256_castpd256_pd128(xy02));
    _mm_store_sd(p0 + 2, z01);
    if (lanes < 2) return;
    double* p1 = a[idx[1]].data();
    _mm_storeu_pd(p1, _mm256_castpd256_pd128(xy13));
    _mm_storeh_pd(p1 + 2, z01);
    if (lanes < 3) return;
    const __m128d z23 = _mm256_extractf128_pd(v.z, 1);
    double* p2 = a[idx[2]].data();
    _mm_storeu_pd(p2, _mm256_extractf128_pd(xy02, 1));
    _mm_store_sd(p2 + 2, z23);
    if (lanes < 4) return;
    double* p3 = a[idx[3]].data();
    _mm_storeu_pd(p3, _mm256_extractf128_pd(xy13, 1));
    _mm_storeh_pd(p3 + 2, z23);
}

// Lanes added in a fixed order (the result must not depend on anything but
// the rows).
inline double lane_sum(V a) {
    alignas(32) double l[4];
    _mm256_store_pd(l, a);
    return (l[0] + l[1]) + (l[2] + l[3]);
}
inline double lane_max(V a) {
    alignas(32) double l[4];
    _mm256_store_pd(l, a);
    return std::max(std::max(l[0], l[1]), std::max(l[2], l[3]));
}

}  // namespace

template <bool kConjugate, bool kTrackOverlap>
SweepSums RowBlocks::sweep_blocks(int first, int stop, int step, const SweepInputs& in,
                                  Grains& grains) {
    Vec3* const v = grains.velocity.data();
    Vec3* const w = grains.spin.data();
    const V beta = _mm256_set1_pd(in.beta);
    const V dilation = _mm256_set1_pd(in.dilation_rate);
    const V dt = _mm256_set1_pd(in.dt);
    const V zero = _mm256_setzero_pd();
    const V one = _mm256_set1_pd(1.0);
    const V tolerance = _mm256_set1_pd(in.penetration_tolerance);
    const V slack = _mm256_set1_pd(kCorrectedOverlapSlack * in.penetration_tolerance);
    V d_syy = zero, d_sxy = zero, abs_change = zero, abs_impulse = zero;
    V max_violation = _mm256_set1_pd(-1e300), change_norm2 = zero;
    for (int k = first; k != stop; k += step) {
        Block& b = blocks_[k];
        const int lanes = block_lanes_[k];
        const V3 n = load3(b.nx, b.ny, b.nz);
        V3 impulse = load3(b.rx, b.ry, b.rz);
        if constexpr (kConjugate) {
            // The conjugate-gradient move of the impulses (ContactSolver::solve).
            BlockDirection& d = directions_[k];
            const V3 move = scale(load3(d.dx, d.dy, d.dz), beta);
            store3(d.dx, d.dy, d.dz, add(move, load3(d.cx, d.cy, d.cz)));
            impulse = add(impulse, move);
        }
        const V3 vi = gather(v, b.i), vj = gather(v, b.j);
        const V3 wi = gather(w, b.i), wj = gather(w, b.j);
        const V branch_y = _mm256_load_pd(b.branch_y);
        // Relative velocity of the contact points (as relative_velocity()).
        V3 u = sub(vi, vj);
        u.x = _mm256_sub_pd(u.x, _mm256_load_pd(b.image_vx));
        u.y = _mm256_fmadd_pd(dilation, branch_y, u.y);
        const V3 lever_spin = add_scaled(scale(wi, _mm256_load_pd(b.radius_i)),
                                         _mm256_load_pd(b.radius_j), wj);
        u = sub(u, cross(lever_spin, n));
        // The local solve (ContactLaw::update), lane by lane.
        const V un = dot(u, n);
        const V rn_old = dot(impulse, n);
        const V gap_rate = _mm256_load_pd(b.gap_rate);
        const V rn = _mm256_fnmadd_pd(_mm256_add_pd(un, gap_rate),
                                      _mm256_load_pd(b.inv_a_normal), rn_old);
        if constexpr (kTrackOverlap) {
            // excess_overlap(): overlap after the step beyond what is allowed.
            const V gap = _mm256_load_pd(b.gap);
            const V overlap_after = _mm256_sub_pd(zero, _mm256_fmadd_pd(dt, un, gap));
            const V corrected_to = _mm256_max_pd(zero, _mm256_fmsub_pd(dt, gap_rate, gap));
            const V allowed = _mm256_max_pd(tolerance, _mm256_add_pd(corrected_to, slack));
            max_violation = _mm256_max_pd(max_violation, _mm256_sub_pd(overlap_after, allowed));
        }
        V3 rt = sub(sub_scaled(impulse, rn_old, n),
                    scale(sub_scaled(u, un, n), _mm256_load_pd(b.inv_a_tangential)));
        const V rt_norm2 = dot(rt, rt);
        const V limit = _mm256_mul_pd(_mm256_load_pd(b.friction), rn);
        const V sliding = _mm256_cmp_pd(rt_norm2, _mm256_mul_pd(limit, limit), _CMP_GT_OQ);
        // Unselected lanes may divide by zero; the blend drops them.
        const V shrink = _mm256_blendv_pd(one, _mm256_div_pd(limit, _mm256_sqrt_pd(rt_norm2)), sliding);
        rt = scale(rt, shrink);
        const V pushing = _mm256_cmp_pd(rn, zero, _CMP_GT_OQ);
        const V3 candidate = add_scaled(rt, rn, n);
        const V3 r_new = {_mm256_and_pd(candidate.x, pushing), _mm256_and_pd(candidate.y, pushing),
                          _mm256_and_pd(candidate.z, pushing)};
        const V3 dr = sub(r_new, impulse);
        store3(b.rx, b.ry, b.rz, r_new);
        // Equal and opposite on the two grains (apply_impulse()).
        const V3 torque_dir = cross(n, dr);
        scatter(v, b.i, add_scaled(vi, _mm256_load_pd(b.inv_mass_i), dr), lanes);
        scatter(v, b.j, sub_scaled(vj, _mm256_load_pd(b.inv_mass_j), dr), lanes);
        scatter(w, b.i, sub_scaled(wi, _mm256_load_pd(b.spin_gain_i), torque_dir), lanes);
        scatter(w, b.j, sub_scaled(wj, _mm256_load_pd(b.spin_gain_j), torque_dir), lanes);
        if constexpr (kConjugate) {
            BlockDirection& d = directions_[k];
            store3(d.cx, d.cy, d.cz, dr);
            change_norm2 = _mm256_add_pd(change_norm2, dot(dr, dr));
        }
        d_syy = _mm256_fmadd_pd(dr.y, branch_y, d_syy);
        d_sxy = _mm256_fmadd_pd(dr.x, branch_y, d_sxy);
        abs_change = _mm256_add_pd(abs_change, abs_sum(dr));
        abs_impulse = _mm256_add_pd(abs_impulse, abs_sum(r_new));
    }
    SweepSums sums;
    sums.d_syy = lane_sum(d_syy);
    sums.d_sxy = lane_sum(d_sxy);
    sums.abs_change = lane_sum(abs_change);
    sums.abs_impulse = lane_sum(abs_impulse);
    sums.max_violation = kTrackOverlap ? std::max(0.0, lane_max(max_violation)) : 0.0;
    sums.change_norm2 = lane_sum(change_norm2);
    return sums;
}

#else

template <bool kConjugate, bool kTrackOverlap>
SweepSums RowBlocks::sweep_blocks(int, int, int, const SweepInputs&, Grains&) {
    throw std::logic_error("RowBlocks::sweep: this build has no vector kernel (AVX2 and FMA)");
}

#endif

}  // namespace granular
