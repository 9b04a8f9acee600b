// The study store on a real SQLite file: records, state changes, removal, and recovery after a
// process died with jobs running.
#include "server/store/study_store.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "core/common/errors.hpp"
#include "tests/support/temp_dir.hpp"

namespace colonflat::server {
namespace {
namespace fs = std::filesystem;

TEST(StudyStore, CreatesRecordsWithSafeIdsAndKeepsTheirState) {
  testing::TempDir tmp;
  StudyStore store(tmp.path());
  const StudyRecord a = store.create("ct.nii.gz");
  EXPECT_TRUE(StudyStore::valid_id(a.id));
  EXPECT_EQ(a.status, StudyStatus::kQueued);
  EXPECT_TRUE(store.start(a.id));
  EXPECT_TRUE(store.set_progress(a.id, "surface", 0.5));
  auto r = store.get(a.id);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, StudyStatus::kRunning);
  EXPECT_EQ(r->stage, "surface");
  EXPECT_DOUBLE_EQ(r->progress, 0.5);
  EXPECT_EQ(r->attempts, 1);
  EXPECT_TRUE(store.set_failed(a.id, "no colon"));
  EXPECT_EQ(store.get(a.id)->error, "no colon");
  const StudyRecord b = store.create("dicom");
  EXPECT_NE(a.id, b.id);
  EXPECT_EQ(store.list().size(), 2u);
  EXPECT_FALSE(store.get("0123456789abcdef"));
}

TEST(StudyStore, SurvivesReopeningAndRecoversInterruptedJobs) {
  testing::TempDir tmp;
  std::string once, twice, queued, ready, deleted;
  {
    StudyStore store(tmp.path());
    once = store.create("a.nii").id;
    store.start(once);
    twice = store.create("b.nii").id;
    store.start(twice);
    store.requeue(twice);  // a shutdown interrupted it once
    store.start(twice);
    queued = store.create("c.nii").id;
    ready = store.create("d.nii").id;
    store.start(ready);
    store.set_ready(ready);
    deleted = store.create("e.nii").id;
    fs::create_directories(store.input_dir(deleted));
    store.mark_deleted(deleted);  // its job was still running
  }                               // the process "dies" with two jobs running
  StudyStore store(tmp.path());
  const std::vector<std::string> requeued = store.recover();
  EXPECT_EQ(requeued, (std::vector<std::string>{once, queued}));
  EXPECT_EQ(store.get(once)->status, StudyStatus::kQueued);
  EXPECT_EQ(store.get(twice)->status, StudyStatus::kFailed);
  EXPECT_NE(store.get(twice)->error.find("interrupted"), std::string::npos);
  EXPECT_EQ(store.get(ready)->status, StudyStatus::kReady);
  EXPECT_FALSE(store.remove_if_deleted(deleted)) << "recover removed it already";
  EXPECT_FALSE(fs::exists(store.input_dir(deleted).parent_path()));
}

// Each transition happens only from the states it leaves: a job's late "ready" or "failed"
// cannot undo a cancel, nothing brings a deleted study back, and a deleted study is invisible.
TEST(StudyStore, TransitionsAreConditional) {
  testing::TempDir tmp;
  StudyStore store(tmp.path());
  const std::string a = store.create("a.nii").id;
  EXPECT_FALSE(store.set_ready(a)) << "queued, not running";
  EXPECT_TRUE(store.start(a));
  EXPECT_FALSE(store.start(a)) << "started twice";
  EXPECT_TRUE(store.cancel(a));
  EXPECT_FALSE(store.set_ready(a));
  EXPECT_FALSE(store.set_failed(a, "late"));
  EXPECT_FALSE(store.set_progress(a, "late", 0.9));
  EXPECT_FALSE(store.requeue(a));
  EXPECT_EQ(store.get(a)->status, StudyStatus::kCancelled);
  EXPECT_EQ(store.get(a)->error, "cancelled");
  EXPECT_FALSE(store.cancel(a)) << "cancelled twice";

  const std::string b = store.create("b.nii").id;
  EXPECT_TRUE(store.start(b));
  EXPECT_TRUE(store.mark_deleted(b));
  EXPECT_FALSE(store.get(b));
  EXPECT_EQ(store.list().size(), 1u);
  EXPECT_FALSE(store.set_ready(b));
  EXPECT_FALSE(store.cancel(b));
  EXPECT_FALSE(store.mark_deleted(b)) << "deleted twice";
  EXPECT_TRUE(store.remove_if_deleted(b));
  EXPECT_FALSE(store.remove_if_deleted(b));
  EXPECT_FALSE(store.remove_if_deleted(a)) << "not deleted";
  EXPECT_TRUE(store.get(a));
}

TEST(StudyStore, RemoveDeletesTheRecordAndTheFiles) {
  testing::TempDir tmp;
  StudyStore store(tmp.path());
  const std::string id = store.create("ct.nii").id;
  fs::create_directories(store.input_dir(id));
  std::ofstream(store.input_dir(id) / "ct.nii") << "x";
  EXPECT_TRUE(store.remove(id));
  EXPECT_FALSE(fs::exists(store.input_dir(id).parent_path()));
  EXPECT_FALSE(store.get(id));
  EXPECT_FALSE(store.remove(id));
}

TEST(StudyStore, PathsAreBuiltOnlyFromValidIds) {
  testing::TempDir tmp;
  StudyStore store(tmp.path());
  for (const std::string bad : {"../../etc", "0123456789ABCDEF", "0123", "0123456789abcdefg", ""}) {
    EXPECT_FALSE(StudyStore::valid_id(bad)) << bad;
    EXPECT_THROW((void)store.study_dir(bad), InvalidInputError) << bad;
    EXPECT_FALSE(store.remove(bad));
  }
}

TEST(StudyStore, UnusableDataDirectoryIsAnIoError) {
  testing::TempDir tmp;
  std::ofstream(tmp.path() / "file") << "x";
  EXPECT_THROW(StudyStore(tmp.path() / "file"), IoError);
}

}  // namespace
}  // namespace colonflat::server
