#pragma once
// How a loop's items are divided among the threads of a team.
#include <algorithm>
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

}  // namespace granular
