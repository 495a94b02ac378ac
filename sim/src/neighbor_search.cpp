#include "granular/neighbor_search.hpp"

#include "granular/config.hpp"
#include "granular/thread_share.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace granular {
namespace {

int wrap_index(int c, int n) {
    c %= n;
    return c < 0 ? c + n : c;
}

int cell_coordinate(double x, double length, int n) {
    int c = static_cast<int>(std::floor(x / length * n));
    return wrap_index(c, n);
}

}  // namespace

void NeighborSearch::find_pairs(const ShearedCell& cell, const std::vector<Vec3>& position,
                                const std::vector<double>& radius, double max_reach,
                                double gap_cutoff, std::vector<CandidatePair>& out) {
    out.clear();
    const double L[3] = {cell.Lx, cell.Ly, cell.Lz};
    for (int d = 0; d < 3; ++d) {
        n_[d] = static_cast<int>(std::floor(L[d] / max_reach));
        // Three distinct cells per direction keep every pair found once and the
        // nearest image unique.
        if (n_[d] < 3)
            throw ConfigError("box length " + std::to_string(L[d]) +
                              " is below 3 interaction ranges (" + std::to_string(max_reach) +
                              "): use more grains or another box.aspect");
    }
    const int n_cells = n_[0] * n_[1] * n_[2];
    const int n_grains = static_cast<int>(position.size());
    grain_cell_.resize(n_grains);
    cell_start_.assign(n_cells + 1, 0);
    for (int i = 0; i < n_grains; ++i) {
        const Vec3& x = position[i];
        const int c = (cell_coordinate(x.x(), L[0], n_[0]) * n_[1] +
                       cell_coordinate(x.y(), L[1], n_[1])) * n_[2] +
                      cell_coordinate(x.z(), L[2], n_[2]);
        grain_cell_[i] = c;
        ++cell_start_[c + 1];
    }
    for (int c = 0; c < n_cells; ++c) cell_start_[c + 1] += cell_start_[c];
    cell_grains_.resize(n_grains);
    {
        std::vector<int32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
        for (int i = 0; i < n_grains; ++i) cell_grains_[fill[grain_cell_[i]]++] = i;
    }

    // Grains i in one contiguous chunk per thread. A chunk's pairs all have
    // their i in it, so the chunks' sorted lists, put one after the other in
    // thread order, are the sorted list of one pass (bit for bit).
    const int team = grain_team(threads_, n_grains, min_grains_per_thread_);
    if (team == 1) {
        collect_pairs(cell, position, radius, gap_cutoff, 0, n_grains, out);
        return;
    }
    chunk_pairs_.resize(team);
    std::vector<std::size_t> offset(team + 1, 0);
#pragma omp parallel num_threads(team)
    {
        const int me = omp_get_thread_num(), size = omp_get_num_threads();
        for (int t = me; t < team; t += size) {
            const auto [first, last] = share(n_grains, t, team);
            collect_pairs(cell, position, radius, gap_cutoff, first, last, chunk_pairs_[t].value);
        }
#pragma omp barrier
#pragma omp single
        {
            for (int t = 0; t < team; ++t) offset[t + 1] = offset[t] + chunk_pairs_[t].value.size();
            out.resize(offset[team]);
        }
        for (int t = me; t < team; t += size)
            std::copy(chunk_pairs_[t].value.begin(), chunk_pairs_[t].value.end(), out.begin() + offset[t]);
    }
}

void NeighborSearch::collect_pairs(const ShearedCell& cell, const std::vector<Vec3>& position,
                                   const std::vector<double>& radius, double gap_cutoff,
                                   int first, int last, std::vector<CandidatePair>& out) const {
    out.clear();
    const double L[3] = {cell.Lx, cell.Ly, cell.Lz};
    const NearestImage nearest_image(cell);
    for (int i = first; i < last; ++i) {
        const Vec3& xi = position[i];
        const int cy = cell_coordinate(xi.y(), L[1], n_[1]);
        const int cz = cell_coordinate(xi.z(), L[2], n_[2]);
        for (int oy = -1; oy <= 1; ++oy) {
            const int ry = cy + oy;
            // Rows beyond the top (bottom) are the image above (below), whose
            // grains sit shear_offset further in x: look them up at x - k_y offset.
            const int ky = ry >= n_[1] ? 1 : (ry < 0 ? -1 : 0);
            const int cyy = wrap_index(ry, n_[1]);
            const int cx = cell_coordinate(xi.x() - ky * cell.shear_offset, L[0], n_[0]);
            for (int ox = -1; ox <= 1; ++ox) {
                const int cxx = wrap_index(cx + ox, n_[0]);
                for (int oz = -1; oz <= 1; ++oz) {
                    const int czz = wrap_index(cz + oz, n_[2]);
                    const int c = (cxx * n_[1] + cyy) * n_[2] + czz;
                    for (int s = cell_start_[c]; s < cell_start_[c + 1]; ++s) {
                        const int j = cell_grains_[s];
                        if (j <= i) continue;
                        const ImageShift k = nearest_image(xi, position[j]);
                        const Vec3 d = cell.branch(xi, position[j], k);
                        const double reach = radius[i] + radius[j] + gap_cutoff;
                        if (d.squaredNorm() < reach * reach) out.push_back({i, j, k});
                    }
                }
            }
        }
    }
    // Each pair can be reached from only one (cell, stencil) combination of i
    // once boxes have >= 3 cells, but the shifted x stencil of the two image
    // rows may still revisit a pair: keep the list unique.
    std::sort(out.begin(), out.end(), [](const CandidatePair& a, const CandidatePair& b) {
        if (a.i != b.i) return a.i < b.i;
        if (a.j != b.j) return a.j < b.j;
        if (a.image.ky != b.image.ky) return a.image.ky < b.image.ky;
        if (a.image.kx != b.image.kx) return a.image.kx < b.image.kx;
        return a.image.kz < b.image.kz;
    });
    out.erase(std::unique(out.begin(), out.end(),
                          [](const CandidatePair& a, const CandidatePair& b) {
                              return a.i == b.i && a.j == b.j && a.image == b.image;
                          }),
              out.end());
}

}  // namespace granular
