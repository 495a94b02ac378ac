#pragma once
// The threads of one contact solve: a team that runs the same work on each
// member, synchronised only by a spinning barrier (spin_barrier.hpp), and
// how the strips of the sweep schedule are divided among them.
//
// The division never changes a number: strips of one parity share no grain
// (sweep_schedule.hpp), each strip's sums are stored in its own slot, and
// every member reduces the slots in strip order. A different split (another
// team size, or one day a split that follows the cores' speeds) moves only
// wall time.
#include "granular/spin_barrier.hpp"
#include "granular/thread_share.hpp"

#include <omp.h>

#include <memory>
#include <vector>

namespace granular {

class SweepTeam {
public:
    SweepTeam(int me, int size, SpinBarrier& barrier) : me_(me), size_(size), barrier_(barrier) {}

    // The member that writes the team's results back.
    bool lead() const { return me_ == 0; }
    void wait() { barrier_.arrive_and_wait(); }

    // fn(strip) for this member's share of the strips parity, parity +
    // parities, ... (of `strips` in all).
    template <class Fn>
    void for_my_strips_of_parity(int strips, int parity, int parities, Fn&& fn) const {
        const auto [first, last] = share(strips / parities, me_, size_);
        for (int t = first; t < last; ++t) fn(parity + parities * t);
    }

    // out[strip] = measure(strip) for this member's share of all strips, then
    // the barrier: afterwards every member may read all of `out`.
    template <class T, class Measure>
    void measure_strips(std::vector<T>& out, Measure&& measure) {
        const auto [first, last] = share(static_cast<int>(out.size()), me_, size_);
        for (int strip = first; strip < last; ++strip) out[strip] = measure(strip);
        wait();
    }

private:
    int me_, size_;
    SpinBarrier& barrier_;
};

// Calls work(team) on each of `threads` threads (the team may be smaller than
// asked for, e.g. under OMP_THREAD_LIMIT); with one thread, outside any
// parallel region, with a barrier that never waits.
template <class Work>
void run_sweep_team(int threads, bool wait_passively, Work&& work) {
    if (threads <= 1) {
        SpinBarrier alone(1);
        SweepTeam team(0, 1, alone);
        work(team);
        return;
    }
    std::unique_ptr<SpinBarrier> barrier;
#pragma omp parallel num_threads(threads)
    {
#pragma omp single
        barrier = std::make_unique<SpinBarrier>(omp_get_num_threads(), wait_passively);
        SweepTeam team(omp_get_thread_num(), omp_get_num_threads(), *barrier);
        work(team);
    }
}

}  // namespace granular
