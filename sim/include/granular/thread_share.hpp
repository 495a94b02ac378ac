#pragma once
// How a loop's items are divided among the threads of a team.
#include <algorithm>
#include <cstddef>
#include <utility>

namespace granular {

// Thread `me` of `team` takes items [first, last) of `count`: contiguous
// shares, in thread order, that differ by at most one item. Work split this
// way and put back together in thread order gives the result of one pass.
inline std::pair<int, int> share(int count, int me, int team) {
    const int base = count / team, extra = count % team;
    const int first = me * base + std::min(me, extra);
    return {first, first + base + (me < extra ? 1 : 0)};
}

// Per-grain loops outside the sweep (the neighbour search, the position
// update, the Verlet drift, the packing of the motion entries) run on one
// thread below this many grains per thread: starting the team would cost
// more than the split saves.
constexpr int kMinGrainsPerThread = 256;

// Threads for a per-grain loop over `grains` grains with up to `threads`.
inline int grain_team(int threads, int grains, int min_grains_per_thread = kMinGrainsPerThread) {
    return threads > 1 && grains >= min_grains_per_thread * threads ? threads : 1;
}

// Bytes of a cache line, the unit the cores pass between them.
inline constexpr std::size_t kCacheLineBytes = 64;

// A value that starts a cache line of its own, for data that the threads of
// a team write side by side in one array (a vector's size and end pointer
// change at every push): two threads' values on one line make every write
// a transfer of the line between the cores ("false sharing"). Measured on
// the rows' chunks of a contact build: 1.65 times the time per pair on two
// threads, none once apart (2026-12-21).
template <class T>
struct alignas(kCacheLineBytes) OwnLine {
    T value;
};
static_assert(sizeof(OwnLine<char>) == kCacheLineBytes, "one value, one line");

}  // namespace granular
