#include "server/http/render_gate.hpp"

#include <algorithm>
#include <string>

#include "core/common/errors.hpp"

namespace colonflat::server {

RenderGate::RenderGate(int slots, int queue_limit) : slots_(slots), queue_limit_(queue_limit) {
  if (slots < 1 || queue_limit < 0)
    throw InvalidInputError("render gate: slots must be ≥ 1 and the queue limit ≥ 0, not " +
                            std::to_string(slots) + " and " + std::to_string(queue_limit));
}

RenderGate::Pass::~Pass() {
  if (gate_) gate_->leave();
}

RenderGate::Pass RenderGate::enter() {
  std::unique_lock lock(mutex_);
  const uint64_t ahead = next_ticket_ - left_;  // rendering or waiting
  if (ahead >= uint64_t(slots_) + uint64_t(queue_limit_)) {
    ++refused_;
    throw Overloaded("the render queue is full (" + std::to_string(queue_limit_) +
                         " requests wait for " + std::to_string(slots_) +
                         " renderers): retry shortly",
                     1);
  }
  const uint64_t ticket = next_ticket_++;
  turn_.wait(lock, [&] { return ticket < left_ + uint64_t(slots_); });
  return Pass(this);
}

void RenderGate::leave() {
  {
    std::lock_guard lock(mutex_);
    ++left_;
  }
  turn_.notify_all();
}

RenderGate::Stats RenderGate::stats() const {
  std::lock_guard lock(mutex_);
  const uint64_t inside = next_ticket_ - left_;
  Stats s;
  s.rendering = int(std::min<uint64_t>(inside, uint64_t(slots_)));
  s.waiting = int(inside - uint64_t(s.rendering));
  s.admitted = std::min(next_ticket_, left_ + uint64_t(slots_));
  s.refused = refused_;
  return s;
}

}  // namespace colonflat::server
