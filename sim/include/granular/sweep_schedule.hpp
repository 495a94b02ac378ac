#pragma once
// The order in which a Gauss–Seidel sweep visits the contact rows.
//
// Rows are grouped into `strips` slabs of equal width in z, by the z of the
// contact's midpoint. Every grain a row touches lies within half a contact
// reach of that midpoint, so when each strip is at least one reach wide, two
// strips of the same parity (0, 2, 4, ... or 1, 3, 5, ...) share no grain and
// can be swept at the same time without changing the result. The strip count
// follows from the box alone, never from the number of threads, so the
// sweep order, and with it every number the simulator writes, is the same
// for any thread count.
//
// Inside a strip the rows are ordered so that no grain appears twice among
// `kSweepWindow` consecutive rows: an update then never has to wait for the
// velocity that the previous update has just stored.
#include <cstdint>
#include <vector>

namespace granular {

// Consecutive rows that touch distinct grains (16 grains for 8 rows): the
// rows of a vector block (row_blocks.hpp). A property of the order, not of
// the machine: every build sweeps the same order.
constexpr int kSweepWindow = 8;
// Largest number of strips (a multiple of 4); more would only add bookkeeping.
constexpr int kMaxStrips = 16;

struct SweepSchedule {
    int strips = 1;
    std::vector<int> strip_begin{0, 0};  // rows of strip s: [strip_begin[s], strip_begin[s+1])
    int window_conflicts = 0;            // rows placed next to a row of the same grain

    int parities() const { return strips > 1 ? 2 : 1; }
    int begin(int s) const { return strip_begin[s]; }
    int end(int s) const { return strip_begin[s + 1]; }
};

// Number of strips, each at least `reach` wide, at most kMaxStrips: a
// multiple of 4 when Lz holds four reaches, else 2, or 1 when Lz holds
// fewer than two reaches.
int strip_count(double Lz, double reach);

// Strip of a height z (any real z; periodic in Lz).
int strip_of(double z, double Lz, int strips);

// How the rows of a strip follow each other before the window rule.
enum class SweepOrder {
    Input,   // the order the rows were made in (the candidate pairs': grains by z)
    Height,  // by the height y of the contact point: a forward sweep carries a
             // change from the bottom of the cell to its top, a backward one
             // back (y is the direction the normal stress crosses)
};

// From each row's strip and grains, the sweep order: order[k] is the input
// row placed at position k. Rows of one strip are contiguous; within a strip
// the input order, or the order of `key` (stable), is kept as far as the
// window rule allows.
// `grains` bounds the grain indices; `threads` share the strips (the order
// does not depend on it).
void schedule_rows(const std::vector<int>& strip, const std::vector<int32_t>& grain_i,
                   const std::vector<int32_t>& grain_j, int strips, SweepSchedule& schedule,
                   int grains, std::vector<int>& order, int threads = 1,
                   const std::vector<double>* key = nullptr);

}  // namespace granular
