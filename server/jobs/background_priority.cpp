#include "server/jobs/background_priority.hpp"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <exception>
#include <thread>

namespace colonflat::server {

void lower_this_thread_priority() {
  const auto tid = static_cast<id_t>(::syscall(SYS_gettid));
  // Only ever lowers: a thread already at kBackgroundNice or below keeps its value. A failure
  // (a sandbox that forbids it) leaves the thread at its priority, which is still correct.
  if (::getpriority(PRIO_PROCESS, tid) < kBackgroundNice)
    (void)::setpriority(PRIO_PROCESS, tid, kBackgroundNice);
}

void run_in_background(const std::function<void()>& work) {
  std::exception_ptr error;
  std::thread worker([&] {
    lower_this_thread_priority();
    try {
      work();
    } catch (...) {
      error = std::current_exception();
    }
  });
  worker.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace colonflat::server
