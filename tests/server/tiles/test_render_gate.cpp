// The render gate: at most `slots` renders at once, the rest admitted in arrival order, and a
// full queue refused at once with 503 + Retry-After. Orders are forced by waiting on the gate's
// own counters (no sleeps deciding the outcome).
#include "server/http/render_gate.hpp"

#include <gtest/gtest.h>
#include <httplib.h>

#include <atomic>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/common/errors.hpp"

namespace colonflat::server {
namespace {

// Spins (yielding) until the gate shows `waiting` requests queued.
void await_waiting(const RenderGate& gate, int waiting) {
  while (gate.stats().waiting != waiting) std::this_thread::yield();
}

TEST(RenderGate, NoMoreThanItsSlotsRenderAtOnce) {
  RenderGate gate(2, 100);
  std::atomic<int> inside{0}, most{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 8; ++t)
    threads.emplace_back([&] {
      for (int k = 0; k < 200; ++k) {
        const RenderGate::Pass pass = gate.enter();
        const int now = ++inside;
        int seen = most.load();
        while (now > seen && !most.compare_exchange_weak(seen, now)) {
        }
        std::this_thread::yield();
        --inside;
      }
    });
  for (auto& t : threads) t.join();
  EXPECT_LE(most.load(), 2);
  EXPECT_EQ(gate.stats().admitted, 1600u);
  EXPECT_EQ(gate.stats().rendering, 0);
}

TEST(RenderGate, WaitersAreAdmittedInArrivalOrder) {
  RenderGate gate(1, 100);
  std::optional<RenderGate::Pass> held(gate.enter());
  std::mutex m;
  std::vector<int> order;
  std::vector<std::thread> waiters;
  for (int k = 0; k < 6; ++k) {
    waiters.emplace_back([&, k] {
      const RenderGate::Pass pass = gate.enter();
      std::lock_guard lock(m);
      order.push_back(k);
    });
    await_waiting(gate, k + 1);  // waiter k is queued before waiter k + 1 starts
  }
  held.reset();
  for (auto& t : waiters) t.join();
  EXPECT_EQ(order, (std::vector<int>{0, 1, 2, 3, 4, 5}));
}

TEST(RenderGate, AFullQueueIsRefusedAtOnceWithRetryAfter) {
  RenderGate gate(1, 2);
  std::optional<RenderGate::Pass> held(gate.enter());
  std::vector<std::thread> waiters;
  for (int k = 0; k < 2; ++k) {
    waiters.emplace_back([&] { const RenderGate::Pass pass = gate.enter(); });
    await_waiting(gate, k + 1);
  }
  try {
    (void)gate.enter();
    ADD_FAILURE() << "a third waiter was queued";
  } catch (const Overloaded& e) {
    EXPECT_EQ(e.status(), 503);
    EXPECT_EQ(e.retry_after_s(), 1);
    httplib::Response res;
    send_problem_for(res, std::current_exception());
    EXPECT_EQ(res.status, 503);
    EXPECT_EQ(res.get_header_value("Retry-After"), "1");
    EXPECT_EQ(res.get_header_value("Content-Type"), "application/problem+json");
    EXPECT_NE(res.body.find("render queue is full"), std::string::npos) << res.body;
  }
  EXPECT_EQ(gate.stats().refused, 1u);
  held.reset();
  for (auto& t : waiters) t.join();
  (void)gate.enter();  // room again
}

// Records the order in which requests of each priority pass the gate.
struct Arrivals {
  std::mutex m;
  std::vector<std::string> order;
  std::vector<std::thread> threads;
  void enter(RenderGate& gate, RenderGate::Priority priority, const std::string& name) {
    threads.emplace_back([&, priority, name] {
      const RenderGate::Pass pass = gate.enter(priority);
      std::lock_guard lock(m);
      order.push_back(name);
    });
  }
  void join() {
    for (auto& t : threads) t.join();
  }
};

TEST(RenderGate, ABackgroundDrawWaitsWhileReadersWait) {
  RenderGate gate(1, 100, std::chrono::hours(1));
  std::optional<RenderGate::Pass> held(gate.enter());
  Arrivals a;
  a.enter(gate, RenderGate::Priority::kBackground, "export");
  await_waiting(gate, 1);
  a.enter(gate, RenderGate::Priority::kReader, "tile 1");
  await_waiting(gate, 2);
  a.enter(gate, RenderGate::Priority::kReader, "tile 2");
  await_waiting(gate, 3);
  held.reset();
  a.join();
  EXPECT_EQ(a.order, (std::vector<std::string>{"tile 1", "tile 2", "export"}));
}

TEST(RenderGate, ABackgroundDrawThatWaitedLongEnoughGoesFirst) {
  RenderGate gate(1, 100, std::chrono::milliseconds(0));  // every background draw is due
  std::optional<RenderGate::Pass> held(gate.enter());
  Arrivals a;
  a.enter(gate, RenderGate::Priority::kReader, "tile 1");
  await_waiting(gate, 1);
  a.enter(gate, RenderGate::Priority::kBackground, "export");
  await_waiting(gate, 2);
  held.reset();
  a.join();
  EXPECT_EQ(a.order, (std::vector<std::string>{"export", "tile 1"}));
}

TEST(RenderGate, BackgroundDrawsAreNeverRefused) {
  RenderGate gate(1, 0);
  std::optional<RenderGate::Pass> held(gate.enter());
  EXPECT_THROW((void)gate.enter(), Overloaded);
  Arrivals a;
  a.enter(gate, RenderGate::Priority::kBackground, "export");
  await_waiting(gate, 1);
  held.reset();
  a.join();
  EXPECT_EQ(a.order, (std::vector<std::string>{"export"}));
  EXPECT_EQ(gate.stats().refused, 1u);
}

TEST(RenderGate, RejectsImpossibleSizes) {
  EXPECT_THROW(RenderGate(0, 10), InvalidInputError);
  EXPECT_THROW(RenderGate(1, -1), InvalidInputError);
}

}  // namespace
}  // namespace colonflat::server
