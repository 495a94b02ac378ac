#pragma once
// The threads of one contact solve: a team that runs the same work on each
// member, synchronised only by a spinning barrier (spin_barrier.hpp).
#include "granular/spin_barrier.hpp"

#include <omp.h>

#include <memory>

namespace granular {

// Calls work(me, team, barrier) on each of `threads` threads (the team may be
// smaller than asked for, e.g. under OMP_THREAD_LIMIT); with one thread,
// outside any parallel region, with a barrier that never waits.
template <class Work>
void run_sweep_team(int threads, bool wait_passively, Work&& work) {
    if (threads <= 1) {
        SpinBarrier alone(1);
        work(0, 1, alone);
        return;
    }
    std::unique_ptr<SpinBarrier> barrier;
#pragma omp parallel num_threads(threads)
    {
#pragma omp single
        barrier = std::make_unique<SpinBarrier>(omp_get_num_threads(), wait_passively);
        work(omp_get_thread_num(), omp_get_num_threads(), *barrier);
    }
}

}  // namespace granular
