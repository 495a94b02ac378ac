#include "granular/sweep_schedule.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace granular {

int strip_count(double Lz, double reach) {
    const int fit = reach > 0.0 ? static_cast<int>(std::floor(Lz / reach)) : kMaxStrips;
    if (fit < 2) return 1;
    if (fit < 4) return 2;
    // A multiple of 4, so that each half-sweep has an even number of
    // strips and two threads get as many each (with 6, one thread sweeps
    // two strips while the other sweeps one and waits).
    return std::min(fit - fit % 4, kMaxStrips);
}

int strip_of(double z, double Lz, int strips) {
    double s = z / Lz;
    s -= std::floor(s);
    const int k = static_cast<int>(s * strips);
    return k >= strips ? strips - 1 : k;
}

namespace {

// How far ahead the ordering looks for a row that fits the window; rows of
// one grain come in runs of about the coordination number, so a short
// look-ahead always finds one in a packing.
constexpr int kLookAhead = 64;

// Per thread: the grains of a strip's rows and the list of pending rows.
struct StripScratch {
    std::vector<std::pair<int32_t, int32_t>> grains;
    std::vector<int> next;  // next pending row in input order (n: none)
};

// Greedy: take the first pending row that shares no grain with the last
// kSweepWindow - 1 rows placed in the strip; if none within the look-ahead,
// the first pending row (counted as a conflict). The pending rows form a
// list in input order, so the scan never steps over a row already placed;
// their grains are copied next to each other first. `last_placed[g]` is the
// position at which grain g was last placed; positions run on across
// strips, and each strip starts kSweepWindow past the previous one, so that
// the window never reaches back into another strip.
void interleave(const int* rows, int n, const std::vector<int32_t>& gi,
                const std::vector<int32_t>& gj, StripScratch& scratch,
                std::vector<int>& last_placed, int& position, int* out, int& conflicts) {
    scratch.grains.resize(n);
    scratch.next.resize(n);
    for (int k = 0; k < n; ++k) {
        scratch.grains[k] = {gi[rows[k]], gj[rows[k]]};
        scratch.next[k] = k + 1;
    }
    const std::pair<int32_t, int32_t>* grains = scratch.grains.data();
    int* next = scratch.next.data();
    position += kSweepWindow;
    int head = 0;
    for (int placed = 0; placed < n; ++placed, ++position) {
        const int oldest_allowed = position - kSweepWindow;  // may be reused
        int pick = -1, before = -1;  // the pick and the pending row before it
        int scanned = 0;
        for (int k = head, previous = -1; k < n && scanned < kLookAhead;
             previous = k, k = next[k], ++scanned) {
            if (last_placed[grains[k].first] <= oldest_allowed &&
                last_placed[grains[k].second] <= oldest_allowed) {
                pick = k;
                before = previous;
                break;
            }
        }
        if (pick < 0) {
            pick = head;
            before = -1;
            ++conflicts;
        }
        if (before < 0) head = next[pick];
        else next[before] = next[pick];
        out[placed] = rows[pick];
        last_placed[grains[pick].first] = position;
        last_placed[grains[pick].second] = position;
    }
}

}  // namespace

void schedule_rows(const std::vector<int>& strip, const std::vector<int32_t>& grain_i,
                   const std::vector<int32_t>& grain_j, int strips, SweepSchedule& schedule,
                   int grains, std::vector<int>& order, int threads,
                   const std::vector<double>* key) {
    const int n = static_cast<int>(strip.size());
    schedule.strips = strips;
    schedule.window_conflicts = 0;
    schedule.strip_begin.assign(strips + 1, 0);
    for (int k = 0; k < n; ++k) ++schedule.strip_begin[strip[k] + 1];
    for (int s = 0; s < strips; ++s) schedule.strip_begin[s + 1] += schedule.strip_begin[s];
    // Stable counting sort by strip.
    std::vector<int> by_strip(n);
    {
        std::vector<int> fill(schedule.strip_begin.begin(), schedule.strip_begin.end() - 1);
        for (int k = 0; k < n; ++k) by_strip[fill[strip[k]]++] = k;
    }
    if (key) {
        const std::vector<double>& y = *key;
#pragma omp parallel for num_threads(threads) schedule(static) if (threads > 1)
        for (int s = 0; s < strips; ++s)
            std::stable_sort(by_strip.begin() + schedule.strip_begin[s],
                             by_strip.begin() + schedule.strip_begin[s + 1],
                             [&y](int a, int b) { return y[a] < y[b]; });
    }
    order.resize(n);
    // Strips are ordered independently of each other, so threads may take
    // them in any split: each thread has its own marks and positions.
    int conflicts = 0;
#pragma omp parallel num_threads(threads) if (threads > 1) reduction(+ : conflicts)
    {
        StripScratch scratch;
        std::vector<int> last_placed(grains, std::numeric_limits<int>::min() / 2);
        int position = 0;
#pragma omp for schedule(static)
        for (int s = 0; s < strips; ++s) {
            const int b = schedule.strip_begin[s], e = schedule.strip_begin[s + 1];
            interleave(by_strip.data() + b, e - b, grain_i, grain_j, scratch, last_placed,
                       position, order.data() + b, conflicts);
        }
    }
    schedule.window_conflicts = conflicts;
}

}  // namespace granular
