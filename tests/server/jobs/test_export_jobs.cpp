// The export job engine with a small work function: its states, progress, failure documents,
// shutdown and the bound on the records it keeps. Latches decide the interleavings, not sleeps.
#include "server/jobs/export_jobs.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <future>
#include <stdexcept>

namespace colonflat::server {
namespace {
using nlohmann::json;
using namespace std::chrono_literals;

// The problem document a failure becomes: its message, and whether it was the shutdown.
json describe(std::exception_ptr error) {
  try {
    std::rethrow_exception(error);
  } catch (const ExportStopped& e) {
    return {{"status", 503}, {"detail", e.what()}};
  } catch (const std::exception& e) {
    return {{"status", 500}, {"detail", e.what()}};
  }
}

// Waits until export `id` of `study` is done or failed, through the change counter.
ExportRecord wait_finished(ExportJobs& jobs, const std::string& study, const std::string& id) {
  for (uint64_t seen = jobs.version();; seen = jobs.wait_for_change(seen, 1000ms)) {
    const auto r = jobs.get(study, id);
    if (!r) throw std::runtime_error("export " + id + " is gone");
    if (r->status == ExportStatus::kDone || r->status == ExportStatus::kFailed) return *r;
  }
}

TEST(ExportJobs, AnExportRunsWithItsProgressAndKeepsItsResult) {
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  ExportJobs jobs(
      1,
      [&](const ExportRecord& job, const ProgressFn& progress) {
        progress("render", 0.5);
        released.wait();
        return json{{"stored", job.server}};
      },
      describe);
  const ExportRecord submitted = jobs.submit("s1", "pacs");
  EXPECT_EQ(submitted.status, ExportStatus::kQueued);
  EXPECT_EQ(submitted.id.size(), 16u);
  for (uint64_t seen = jobs.version(); jobs.get("s1", submitted.id)->stage != "render";)
    seen = jobs.wait_for_change(seen, 1000ms);
  const ExportRecord running = *jobs.get("s1", submitted.id);
  EXPECT_EQ(running.status, ExportStatus::kRunning);
  EXPECT_EQ(running.progress, 0.5);
  release.set_value();
  const ExportRecord done = wait_finished(jobs, "s1", submitted.id);
  EXPECT_EQ(done.status, ExportStatus::kDone);
  EXPECT_EQ(done.progress, 1.0);
  EXPECT_EQ(done.result, (json{{"stored", "pacs"}}));
  EXPECT_FALSE(jobs.get("another study", submitted.id)) << "an export belongs to its study";
  ASSERT_EQ(jobs.list("s1").size(), 1u);
  EXPECT_TRUE(jobs.list("another study").empty());
}

TEST(ExportJobs, AFailureIsKeptAsItsProblemDocument) {
  ExportJobs jobs(
      1,
      [](const ExportRecord&, const ProgressFn&) -> json {
        throw std::runtime_error("PACS 'x' stored 1 of 7 instances");
      },
      describe);
  const ExportRecord r = wait_finished(jobs, "s", jobs.submit("s", "x").id);
  EXPECT_EQ(r.status, ExportStatus::kFailed);
  EXPECT_EQ(r.error["status"], 500);
  EXPECT_EQ(r.error["detail"], "PACS 'x' stored 1 of 7 instances");
  EXPECT_TRUE(r.result.is_null());
}

TEST(ExportJobs, AStopFailsTheRunningAndTheQueuedExports) {
  std::promise<void> started, release;
  std::shared_future<void> released = release.get_future().share();
  std::atomic<int> stopped{0}, finished{0};
  {
    ExportJobs jobs(
        1,
        [&](const ExportRecord&, const ProgressFn& progress) {
          started.set_value();
          released.wait();
          progress("render", 0.5);  // throws once the stop began
          ++finished;
          return json{{"stored", "never"}};
        },
        [&](std::exception_ptr error) {
          const json problem = describe(error);
          // The queued export is failed first, inside the stop: only then may the running one
          // go on, and find the service stopping at its next progress report.
          if (problem["status"] == 503 && ++stopped == 1) release.set_value();
          return problem;
        });
    const std::string a = jobs.submit("s", "pacs").id, b = jobs.submit("s", "pacs").id;
    started.get_future().wait();  // a runs, b waits in the queue
    EXPECT_EQ(jobs.get("s", a)->status, ExportStatus::kRunning);
    EXPECT_EQ(jobs.get("s", b)->status, ExportStatus::kQueued);
  }
  EXPECT_EQ(stopped, 2) << "both the queued and the running export fail with the stop";
  EXPECT_EQ(finished, 0);
}

TEST(ExportJobs, OnlyTheNewestFinishedRecordsAreKept) {
  ExportJobs jobs(
      1, [](const ExportRecord& job, const ProgressFn&) { return json(job.id); }, describe, 2);
  std::vector<std::string> ids;
  for (int n = 0; n < 3; ++n) {
    ids.push_back(jobs.submit("s", "pacs").id);
    wait_finished(jobs, "s", ids.back());
  }
  EXPECT_FALSE(jobs.get("s", ids[0])) << "the oldest finished export is forgotten";
  EXPECT_TRUE(jobs.get("s", ids[1]));
  EXPECT_TRUE(jobs.get("s", ids[2]));
}

}  // namespace
}  // namespace colonflat::server
