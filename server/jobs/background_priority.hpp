#pragma once
// Background work (precompute jobs, exports, the CPU part of opening a study) runs at a lower CPU
// priority than the threads that answer readers, so that on a machine with few cores a reading
// room's tiles keep their latency while it runs: the scheduler gives a nice-10 thread about a
// tenth of a core's share against a nice-0 one, and all of it when readers leave the CPU idle.
#include <functional>

namespace colonflat::server {

/// The nice value of background threads.
inline constexpr int kBackgroundNice = 10;

/// Lowers the calling thread's priority to kBackgroundNice (Linux: per thread). Unprivileged
/// threads cannot raise it again: call it only on threads that do background work for good
/// (job workers). Threads it starts afterwards inherit it (OpenMP teams, say).
void lower_this_thread_priority();

/// Runs `work` on a new thread at kBackgroundNice and waits for it; rethrows what it throws.
/// For background parts of a request (the CPU-heavy reading of a study being opened), whose
/// HTTP thread keeps its priority.
void run_in_background(const std::function<void()>& work);

}  // namespace colonflat::server
