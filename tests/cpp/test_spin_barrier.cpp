// The solver's own barrier (spin_barrier.hpp): nobody passes before all
// have arrived, and what one thread wrote before it every thread sees after.
#include "granular/spin_barrier.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <thread>
#include <vector>

using namespace granular;

namespace {

// Each thread writes its phase into its own slot, waits, and checks that
// every slot holds the phase; a second wait keeps a fast thread from
// writing the next phase while a slow one still checks.
int phases_seen_out_of_order(int parties, bool yield_at_once, int phases) {
    SpinBarrier barrier(parties, yield_at_once);
    std::vector<int> slot(parties, -1);
    std::vector<int> errors(parties, 0);
    auto work = [&](int me) {
        for (int phase = 0; phase < phases; ++phase) {
            slot[me] = phase;
            barrier.arrive_and_wait();
            for (int other = 0; other < parties; ++other) errors[me] += slot[other] != phase;
            barrier.arrive_and_wait();
        }
    };
    std::vector<std::thread> threads;
    for (int t = 1; t < parties; ++t) threads.emplace_back(work, t);
    work(0);
    for (std::thread& t : threads) t.join();
    int total = 0;
    for (int e : errors) total += e;
    return total;
}

}  // namespace

TEST(SpinBarrier, NoThreadPassesBeforeAllHaveArrived) {
    EXPECT_EQ(phases_seen_out_of_order(2, false, 20000), 0);
    EXPECT_EQ(phases_seen_out_of_order(3, true, 2000), 0);  // more threads than cores
}

TEST(SpinBarrier, OnePartyNeverWaits) {
    // On a thread of its own, so that a barrier that waits for a second
    // party fails the test (after 10 s) instead of hanging it.
    auto alone = std::make_shared<SpinBarrier>(1);
    auto done = std::make_shared<std::atomic<bool>>(false);
    std::thread([alone, done] {
        for (int k = 0; k < 1000; ++k) alone->arrive_and_wait();
        done->store(true);
    }).detach();
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (!done->load() && std::chrono::steady_clock::now() < deadline)
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    EXPECT_TRUE(done->load()) << "a barrier of one party waited";
}
