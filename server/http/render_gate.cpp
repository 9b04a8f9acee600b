#include "server/http/render_gate.hpp"

#include <string>

#include "core/common/errors.hpp"

namespace colonflat::server {

RenderGate::RenderGate(int slots, int queue_limit, std::chrono::milliseconds background_max_wait)
    : slots_(slots), queue_limit_(queue_limit), background_max_wait_(background_max_wait) {
  if (slots < 1 || queue_limit < 0)
    throw InvalidInputError("render gate: slots must be ≥ 1 and the queue limit ≥ 0, not " +
                            std::to_string(slots) + " and " + std::to_string(queue_limit));
}

RenderGate::Pass::~Pass() {
  if (gate_) gate_->leave();
}

RenderGate::Pass RenderGate::enter(Priority priority) {
  std::unique_lock lock(mutex_);
  if (priority == Priority::kReader && readers_.size() >= size_t(queue_limit_) &&
      rendering_ >= slots_) {
    ++refused_;
    throw Overloaded("the render queue is full (" + std::to_string(queue_limit_) +
                         " requests wait for " + std::to_string(slots_) +
                         " renderers): retry shortly",
                     1);
  }
  Waiter self{std::chrono::steady_clock::now()};
  (priority == Priority::kReader ? readers_ : background_).push_back(&self);
  admit();
  turn_.wait(lock, [&] { return self.admitted; });
  return Pass(this);
}

void RenderGate::leave() {
  {
    std::lock_guard lock(mutex_);
    --rendering_;
    admit();
  }
  turn_.notify_all();
}

void RenderGate::admit() {
  while (rendering_ < slots_ && !(readers_.empty() && background_.empty())) {
    const bool background_due =
        !background_.empty() &&
        (readers_.empty() ||
         std::chrono::steady_clock::now() - background_.front()->since >= background_max_wait_);
    std::deque<Waiter*>& queue = background_due ? background_ : readers_;
    queue.front()->admitted = true;
    queue.pop_front();
    ++rendering_;
    ++admitted_;
  }
}

RenderGate::Stats RenderGate::stats() const {
  std::lock_guard lock(mutex_);
  return {rendering_, int(readers_.size() + background_.size()), admitted_, refused_};
}

}  // namespace colonflat::server
