// The job runner on a real SQLite store, with a small job that reports progress and publishes a
// file the way the precompute publishes a study. Each race is forced through the runner's hooks
// and latches (an interleaving, not a sleep, decides what happens), and each fails on the runner
// before issue 14 (unconditional state writes, the change counter bumped outside the mutex).
#include "server/jobs/job_runner.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>
#include <latch>
#include <thread>

#include "tests/support/temp_dir.hpp"

namespace colonflat::server {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;

// A one-shot gate: the waiting side blocks until the other opens it.
class Gate {
 public:
  void open() { promise_.set_value(); }
  void wait() { future_.wait(); }

 private:
  std::promise<void> promise_;
  std::shared_future<void> future_ = promise_.get_future().share();
};

// The job: two progress reports, then its output published into study_dir (as publish_study
// does), optionally pausing before it publishes.
JobRunner::Job publishing_job(StudyStore& store, Gate* before_publish = nullptr,
                              Gate* paused = nullptr) {
  return [&store, before_publish, paused](const StudyRecord& r, const ProgressFn& progress) {
    progress("one", 0.25);
    progress("two", 0.5);
    if (paused) paused->open();
    if (before_publish) before_publish->wait();
    fs::create_directories(store.study_dir(r.id));
    std::ofstream(store.study_dir(r.id) / "study.json") << "{}";
  };
}

// A hook that, at `point` for `id`, says so and waits for the test to let it go on.
struct Pause {
  std::string point, id;
  Gate reached, resume;
  JobRunner::Hook hook() {
    return [this](std::string_view at, const std::string& who) {
      if (at == point && who == id) {
        reached.open();
        resume.wait();
      }
    };
  }
};

TEST(JobRunner, AJobRunsToReady) {
  testing::TempDir tmp;
  StudyStore store(tmp.path());
  const std::string id = store.create("ct.nii").id;
  {
    JobRunner jobs(store, 1, publishing_job(store));
    jobs.enqueue(id);
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    while (store.get(id)->status != StudyStatus::kReady &&
           std::chrono::steady_clock::now() < deadline)
      jobs.wait_for_change(jobs.version(), 100ms);
  }
  EXPECT_EQ(store.get(id)->status, StudyStatus::kReady);
  EXPECT_TRUE(fs::exists(store.study_dir(id) / "study.json"));
}

// Runs one study's job, cancelling it when the worker reaches the hook `point`; returns the
// study's record once the worker has finished.
StudyRecord cancelled_at(StudyStore& store, const std::string& point) {
  const std::string id = store.create("ct.nii").id;
  Pause pause{point, id};
  {
    JobRunner jobs(store, 1, publishing_job(store), pause.hook());
    jobs.enqueue(id);
    pause.reached.wait();
    EXPECT_TRUE(jobs.cancel(id));
    pause.resume.open();
  }  // joins the worker, which finishes the job
  EXPECT_FALSE(fs::exists(store.study_dir(id))) << "a cancelled study keeps no output";
  return *store.get(id);
}

// Cancelled after its files are published but before it is marked ready: it stays cancelled and
// keeps no output (before: "ready" overwrote the cancel).
TEST(JobRunner, ACancelJustBeforeReadyWins) {
  testing::TempDir tmp;
  StudyStore store(tmp.path());
  EXPECT_EQ(cancelled_at(store, "before ready").status, StudyStatus::kCancelled);
}

// Cancelled after a worker took it from the queue but before it started: it never runs (before:
// "running" overwrote the cancel, and the job then stopped at its first report, leaving the study
// running for ever).
TEST(JobRunner, ACancelBeforeTheStartWins) {
  testing::TempDir tmp;
  StudyStore store(tmp.path());
  const StudyRecord r = cancelled_at(store, "before start");
  EXPECT_EQ(r.status, StudyStatus::kCancelled);
  EXPECT_EQ(r.attempts, 0);
}

// Deleted while the job runs, which then publishes its files: nothing of the study is left, no
// record and no directory (before: the delete removed the files first and the job wrote them
// back).
TEST(JobRunner, ADeleteDuringThePublishLeavesNothing) {
  testing::TempDir tmp;
  StudyStore store(tmp.path());
  const std::string id = store.create("ct.nii").id;
  fs::create_directories(store.input_dir(id));
  Gate publish, paused;
  {
    JobRunner jobs(store, 1, publishing_job(store, &publish, &paused));
    jobs.enqueue(id);
    paused.wait();
    ASSERT_TRUE(store.mark_deleted(id));
    jobs.remove_deleted(id);  // running: its worker removes the study when the job ends
    EXPECT_FALSE(store.get(id));
    publish.open();
  }
  EXPECT_FALSE(store.get(id));
  EXPECT_FALSE(fs::exists(store.study_dir(id).parent_path()));
  EXPECT_FALSE(store.remove_if_deleted(id)) << "the worker removed it";
}

// A change announced while an event stream is between its check and its sleep still wakes it
// (before: the counter was bumped outside the mutex, and the stream slept through the change
// until its timeout).
TEST(JobRunner, NoWakeUpIsLost) {
  testing::TempDir tmp;
  StudyStore store(tmp.path());
  const std::string id = store.create("ct.nii").id;
  const std::thread::id test_thread = std::this_thread::get_id();
  Gate notifier_at_the_door, waiter_checked;
  std::atomic<bool> notified{false};
  const JobRunner::Hook hook = [&](std::string_view at, const std::string&) {
    const bool on_worker = std::this_thread::get_id() != test_thread;
    if (at == "before notify" && on_worker && !notified.exchange(true)) {  // "running"
      notifier_at_the_door.open();
      waiter_checked.wait();
    } else if (at == "before wait" && !on_worker) {
      waiter_checked.open();
      // Give the notifier the chance to announce now, between the check and the sleep; with the
      // counter under the mutex it cannot, and it goes on once the waiter sleeps.
      std::this_thread::sleep_for(50ms);
    }
  };
  Gate go_on;  // the job itself waits: no later report may wake the waiter instead
  JobRunner jobs(
      store, 1,
      [&](const StudyRecord&, const ProgressFn& progress) {
        go_on.wait();
        progress("one", 0.5);
      },
      hook);
  jobs.enqueue(id);  // announced on this thread; the worker's "running" stops at the hook
  notifier_at_the_door.wait();
  const uint64_t before = jobs.version();
  const auto start = std::chrono::steady_clock::now();
  const uint64_t seen = jobs.wait_for_change(before, 5s);
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  go_on.open();
  EXPECT_GT(seen, before);
  EXPECT_LT(waited, 2.0) << "the waiter slept through the change";
}

}  // namespace
}  // namespace colonflat::server
