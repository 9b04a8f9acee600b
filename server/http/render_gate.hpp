#pragma once
// Admission to the render stage: at most `slots` renders at once, the others wait their turn in
// arrival order (first come, first served: no request starves behind later ones), and at most
// `queue_limit` wait — past that a request is refused at once (503 with Retry-After) instead of
// queueing work no client will wait for. A pass covers the draw only: encoding, file and network
// work happen outside it.
#include <condition_variable>
#include <cstdint>
#include <mutex>

#include "server/http/problem.hpp"

namespace colonflat::server {

class RenderGate {
 public:
  /// Preconditions: slots ≥ 1, queue_limit ≥ 0 (InvalidInputError otherwise).
  RenderGate(int slots, int queue_limit);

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

  /// Waits for a slot in arrival order. Throws Overloaded when queue_limit requests wait already.
  [[nodiscard]] Pass enter();

  struct Stats {
    int rendering = 0, waiting = 0;      ///< now
    uint64_t admitted = 0, refused = 0;  ///< since the start
  };
  [[nodiscard]] Stats stats() const;

 private:
  void leave();

  const int slots_, queue_limit_;
  mutable std::mutex mutex_;
  std::condition_variable turn_;
  // Tickets in arrival order: ticket t may render once t < left_ + slots_.
  uint64_t next_ticket_ = 0, left_ = 0;
  uint64_t refused_ = 0;
};

}  // namespace colonflat::server
