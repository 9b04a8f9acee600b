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
  store.set_running(a.id);
  store.set_progress(a.id, "surface", 0.5);
  auto r = store.get(a.id);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, StudyStatus::kRunning);
  EXPECT_EQ(r->stage, "surface");
  EXPECT_DOUBLE_EQ(r->progress, 0.5);
  EXPECT_EQ(r->attempts, 1);
  store.set_failed(a.id, "no colon");
  EXPECT_EQ(store.get(a.id)->error, "no colon");
  const StudyRecord b = store.create("dicom");
  EXPECT_NE(a.id, b.id);
  EXPECT_EQ(store.list().size(), 2u);
  EXPECT_FALSE(store.get("0123456789abcdef"));
}

TEST(StudyStore, SurvivesReopeningAndRecoversInterruptedJobs) {
  testing::TempDir tmp;
  std::string once, twice, queued, ready;
  {
    StudyStore store(tmp.path());
    once = store.create("a.nii").id;
    store.set_running(once);
    twice = store.create("b.nii").id;
    store.set_running(twice);
    store.set_running(twice);
    queued = store.create("c.nii").id;
    ready = store.create("d.nii").id;
    store.set_ready(ready);
  }  // the process "dies" with two jobs running
  StudyStore store(tmp.path());
  const std::vector<std::string> requeued = store.recover();
  EXPECT_EQ(requeued, (std::vector<std::string>{once, queued}));
  EXPECT_EQ(store.get(once)->status, StudyStatus::kQueued);
  EXPECT_EQ(store.get(twice)->status, StudyStatus::kFailed);
  EXPECT_NE(store.get(twice)->error.find("interrupted"), std::string::npos);
  EXPECT_EQ(store.get(ready)->status, StudyStatus::kReady);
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
