#pragma once
// A barrier for the threads of one contact solve that waits by spinning.
//
// A Gauss–Seidel sweep at N = 1000 takes ~25 microseconds and needs two
// barriers (one per half-sweep), so a barrier must cost well under a microsecond. libgomp's
// barrier makes a futex system call at every completion, even when nobody
// sleeps (~2 microseconds on this virtual machine, ~10 % of a step at one
// thread, perf/strace, simulator 0.5). Here the last thread to arrive only
// bumps a generation counter that the others watch. The solver runs at most
// as many threads as cores (thread_policy.hpp); should a thread lose its
// core anyway, the waiters yield after a while instead of burning it. With
// OMP_WAIT_POLICY=PASSIVE (shared cores, e.g. tests run side by side) they
// yield at once.
#include <atomic>
#include <thread>

namespace granular {

class SpinBarrier {
public:
    explicit SpinBarrier(int parties, bool yield_at_once = false)
        : parties_(parties), spins_before_yield_(yield_at_once ? 0 : kSpinsBeforeYield) {}
    SpinBarrier(const SpinBarrier&) = delete;
    SpinBarrier& operator=(const SpinBarrier&) = delete;

    // Blocks until all parties have called it; everything a thread wrote
    // before it is visible to every thread after it.
    void arrive_and_wait() {
        if (parties_ <= 1) return;
        const unsigned generation = generation_.load(std::memory_order_acquire);
        if (arrived_.fetch_add(1, std::memory_order_acq_rel) + 1 == parties_) {
            arrived_.store(0, std::memory_order_relaxed);
            generation_.store(generation + 1, std::memory_order_release);
            return;
        }
        for (long spins = 0; generation_.load(std::memory_order_acquire) == generation; ++spins)
            if (spins >= spins_before_yield_) std::this_thread::yield();
    }

private:
    // ~100 microseconds of spinning: longer than any half-sweep at the
    // sizes the solver is run at, far shorter than a scheduler time slice.
    static constexpr long kSpinsBeforeYield = 1L << 16;
    const int parties_;
    const long spins_before_yield_;
    std::atomic<int> arrived_{0};
    std::atomic<unsigned> generation_{0};
};

}  // namespace granular
