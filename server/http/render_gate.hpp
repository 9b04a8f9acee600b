#pragma once
// Admission to the render stage: at most `slots` renders at once, the others wait their turn.
// Readers' requests (tiles, views) go in arrival order (first come, first served: none starves
// behind later ones), and at most `queue_limit` wait — past that a request is refused at once
// (503 with Retry-After) instead of queueing work no client will wait for. Background draws (an
// export's parts) yield: one is admitted only when no reader waits, or once it has waited
// `background_max_wait` (so a busy reading room delays an export but never stops it); they are
// never refused (their number is bounded by the workers that make them). A pass covers the draw
// only: encoding, file and network work happen outside it.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>

#include "server/http/problem.hpp"

namespace colonflat::server {

class RenderGate {
 public:
  enum class Priority { kReader, kBackground };

  /// Preconditions: slots ≥ 1, queue_limit ≥ 0 (InvalidInputError otherwise).
  RenderGate(int slots, int queue_limit,
             std::chrono::milliseconds background_max_wait = std::chrono::seconds(2));

  /// Holds a slot until destroyed.
  class Pass {
   public:
    Pass(Pass&& other) noexcept : gate_(other.gate_) { other.gate_ = nullptr; }
    Pass(const Pass&) = delete;
    Pass& operator=(const Pass&) = delete;
    Pass& operator=(Pass&&) = delete;
    ~Pass();

   private:
    friend class RenderGate;
    explicit Pass(RenderGate* gate) : gate_(gate) {}
    RenderGate* gate_;
  };

  /// Waits for a slot. Throws Overloaded when queue_limit readers' requests wait already.
  [[nodiscard]] Pass enter(Priority priority = Priority::kReader);

  struct Stats {
    int rendering = 0, waiting = 0;      ///< now (waiting: readers and background)
    uint64_t admitted = 0, refused = 0;  ///< since the start
  };
  [[nodiscard]] Stats stats() const;

 private:
  struct Waiter {
    std::chrono::steady_clock::time_point since;
    bool admitted = false;
  };
  void leave();
  void admit();  // fills the free slots from the queues; needs mutex_

  const int slots_, queue_limit_;
  const std::chrono::milliseconds background_max_wait_;
  mutable std::mutex mutex_;
  std::condition_variable turn_;
  std::deque<Waiter*> readers_, background_;  // arrival order; each waiter lives in its enter()
  int rendering_ = 0;
  uint64_t admitted_ = 0, refused_ = 0;
};

}  // namespace colonflat::server
