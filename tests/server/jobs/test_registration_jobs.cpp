// The registration jobs with a small work function: a pair runs to done with its steps and
// progress, a failure keeps its problem, and a pair submitted again or forgotten while its job
// runs makes that job's result void (discarded, never done). Latches decide the interleavings,
// not sleeps.
#include "server/jobs/registration_jobs.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <future>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

namespace colonflat::server {
namespace {
using nlohmann::json;
using namespace std::chrono_literals;

json describe(std::exception_ptr error) {
  try {
    std::rethrow_exception(error);
  } catch (const std::exception& e) {
    return {{"status", 500}, {"detail", e.what()}};
  }
}

const SeriesPair kPair{"aaaaaaaaaaaaaaaa", "bbbbbbbbbbbbbbbb"};

// Waits until `done(record)` holds for the pair's record (which must exist), through the counter.
RegistrationRecord wait_until(RegistrationJobs& jobs,
                              const std::function<bool(const RegistrationRecord&)>& done) {
  for (uint64_t seen = jobs.version();; seen = jobs.wait_for_change(seen, 1000ms)) {
    const auto r = jobs.get(kPair);
    if (!r) throw std::runtime_error("the pair has no record");
    if (done(*r)) return *r;
  }
}

bool finished(const RegistrationRecord& r) {
  return r.status == RegistrationStatus::kDone || r.status == RegistrationStatus::kFailed;
}

// A work function that reports progress, then waits for `release` before it returns its ticket
// as its steps; the tickets of the jobs whose results were discarded go into `discarded`.
struct GatedWork {
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  std::mutex mutex;
  std::vector<uint64_t> discarded;
  std::atomic<int> started{0};

  RegistrationJobs::Work work() {
    return [this](const RegistrationRecord& job, const ProgressFn& progress) {
      ++started;
      progress("register", 0.5);
      released.wait();
      progress("register", 1.0);  // a stale job stops here
      return json{{"ticket", job.ticket}};
    };
  }
  RegistrationJobs::Discard discard() {
    return [this](const RegistrationRecord& job) {
      std::lock_guard lock(mutex);
      discarded.push_back(job.ticket);
    };
  }
};

TEST(RegistrationJobs, APairRunsWithItsProgressToDone) {
  GatedWork gate;
  RegistrationJobs jobs(gate.work(), describe, gate.discard());
  jobs.submit("exam", kPair);
  const RegistrationRecord running =
      wait_until(jobs, [](const RegistrationRecord& r) { return r.stage == "register"; });
  EXPECT_EQ(running.status, RegistrationStatus::kRunning);
  EXPECT_EQ(running.progress, 0.5);
  EXPECT_EQ(running.exam_id, "exam");
  gate.release.set_value();
  const RegistrationRecord done = wait_until(jobs, finished);
  EXPECT_EQ(done.status, RegistrationStatus::kDone);
  EXPECT_EQ(done.progress, 1.0);
  EXPECT_EQ(done.steps, (json{{"ticket", done.ticket}}));
  EXPECT_TRUE(gate.discarded.empty());
}

TEST(RegistrationJobs, AFailureKeepsItsProblem) {
  RegistrationJobs jobs([](const RegistrationRecord&, const ProgressFn&) -> json {
    throw std::runtime_error("the two series share no wall");
  }, describe, [](const RegistrationRecord&) {});
  jobs.submit("exam", kPair);
  const RegistrationRecord failed = wait_until(jobs, finished);
  EXPECT_EQ(failed.status, RegistrationStatus::kFailed);
  EXPECT_EQ(failed.error["detail"], "the two series share no wall");
  EXPECT_TRUE(failed.steps.is_null());
}

// A series flattened again while its pair registers: the running job is of the old flattening.
TEST(RegistrationJobs, APairSubmittedAgainWhileRunningDiscardsTheOldResult) {
  GatedWork gate;
  RegistrationJobs jobs(gate.work(), describe, gate.discard());
  jobs.submit("exam", kPair);
  const uint64_t first =
      wait_until(jobs, [](const RegistrationRecord& r) { return r.stage == "register"; }).ticket;
  jobs.submit("exam", kPair);
  EXPECT_EQ(jobs.get(kPair)->status, RegistrationStatus::kQueued);
  gate.release.set_value();
  const RegistrationRecord done = wait_until(jobs, finished);
  EXPECT_EQ(done.status, RegistrationStatus::kDone);
  EXPECT_NE(done.ticket, first);
  EXPECT_EQ(done.steps, (json{{"ticket", done.ticket}})) << "the second job's result";
  EXPECT_EQ(gate.started.load(), 2);
  std::lock_guard lock(gate.mutex);
  EXPECT_EQ(gate.discarded, std::vector<uint64_t>{first});
}

// A series deleted while its pair registers: the record goes at once, the job stops at its next
// progress report and its output is discarded.
TEST(RegistrationJobs, AForgottenSeriesStopsItsRunningJob) {
  GatedWork gate;
  RegistrationJobs jobs(gate.work(), describe, gate.discard());
  jobs.submit("exam", kPair);
  const uint64_t ticket =
      wait_until(jobs, [](const RegistrationRecord& r) { return r.stage == "register"; }).ticket;
  jobs.forget(kPair.b);
  EXPECT_FALSE(jobs.get(kPair).has_value());
  gate.release.set_value();
  for (int i = 0; i < 500; ++i) {
    {
      std::lock_guard lock(gate.mutex);
      if (!gate.discarded.empty()) break;
    }
    std::this_thread::sleep_for(10ms);
  }
  std::lock_guard lock(gate.mutex);
  EXPECT_EQ(gate.discarded, std::vector<uint64_t>{ticket});
  EXPECT_FALSE(jobs.get(kPair).has_value()) << "a stopped job never brings its record back";
}

TEST(RegistrationJobs, AStoredRegistrationIsDoneAtOnce) {
  RegistrationJobs jobs([](const RegistrationRecord&, const ProgressFn&) { return json(); },
                        describe, [](const RegistrationRecord&) {});
  jobs.set_done("exam", kPair, json::array({{{"name", "warp"}, {"residual_mm", 1.5}}}));
  const auto r = jobs.get(kPair);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, RegistrationStatus::kDone);
  EXPECT_EQ(r->steps[0]["name"], "warp");
  EXPECT_FALSE(jobs.get({kPair.b, kPair.a}).has_value()) << "a pair is ordered";
}

}  // namespace
}  // namespace colonflat::server
