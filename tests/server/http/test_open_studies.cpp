// The open studies on a real store and a precomputed study of the small phantom: one loader per
// study, a load forgotten meanwhile (a re-flatten, a delete) not kept, the least recently used
// closed first. The hook decides each interleaving, not a sleep.
#include "server/http/open_studies.hpp"

#include <gtest/gtest.h>

#include <future>
#include <thread>

#include "server/http/problem.hpp"
#include "tests/support/study_cache.hpp"
#include "tests/support/temp_dir.hpp"

namespace colonflat::server {
namespace {
namespace fs = std::filesystem;

// A store whose studies are ready copies of the small phantom's precomputed study.
class OpenStudiesTest : public ::testing::Test {
 protected:
  std::string add_ready_study() {
    const StudyRecord r = store.create("ct.nii.gz");
    fs::create_directories(store.study_dir(r.id).parent_path());
    fs::copy(testing::small_study_dir(), store.study_dir(r.id), fs::copy_options::recursive);
    EXPECT_TRUE(store.start(r.id));
    EXPECT_TRUE(store.set_ready(r.id));
    return r.id;
  }
  static OpenStudies::Options options(int max_open = 4,
                                      decltype(OpenStudies::Options::hook) hook = {}) {
    OpenStudies::Options o;
    o.renderer.backend = render::Backend::kCpu;  // no context needed for what these check
    o.max_open = max_open;
    o.hook = std::move(hook);
    return o;
  }

  testing::TempDir dir;
  StudyStore store{dir.path() / "data"};
};

TEST_F(OpenStudiesTest, ALoadForgottenMeanwhileIsNotKept) {
  const std::string id = add_ready_study();
  std::promise<void> loaded, forgotten;
  OpenStudies studies(store, options(4, [&](std::string_view point, const std::string&) {
                        if (point != "loaded") return;
                        loaded.set_value();
                        forgotten.get_future().wait();
                      }));
  auto first = std::async(std::launch::async, [&] { return studies.get(id); });
  loaded.get_future().wait();  // read, not yet kept: now the study is flattened again
  studies.forget(id);
  forgotten.set_value();
  EXPECT_TRUE(first.get()) << "the request that loaded still gets its answer";
  EXPECT_EQ(studies.count(), 0u) << "what it read may be the old flattening: not kept";
  EXPECT_EQ(studies.opened_total(), 1u);
}

TEST_F(OpenStudiesTest, ConcurrentRequestsShareOneLoad) {
  const std::string id = add_ready_study();
  std::promise<void> loaded, waiting, release;
  std::shared_future<void> released = release.get_future().share();
  OpenStudies studies(store, options(4, [&](std::string_view point, const std::string&) {
                        if (point == "loaded") {
                          loaded.set_value();
                          released.wait();
                        } else if (point == "waiting") {
                          waiting.set_value();
                        }
                      }));
  auto first = std::async(std::launch::async, [&] { return studies.get(id); });
  loaded.get_future().wait();
  auto second = std::async(std::launch::async, [&] { return studies.get(id); });
  waiting.get_future().wait();  // the second request waits for the first one's load
  release.set_value();
  EXPECT_EQ(first.get(), second.get());
  EXPECT_EQ(studies.opened_total(), 1u);
  EXPECT_EQ(studies.count(), 1u);
}

TEST_F(OpenStudiesTest, TheLeastRecentlyUsedStudyClosesFirstAndErrorsAreNotKept) {
  const std::string a = add_ready_study(), b = add_ready_study(), c = add_ready_study();
  OpenStudies studies(store, options(2));
  const auto first_a = studies.get(a);
  studies.get(b);
  studies.get(a);  // b is now the least recently used
  studies.get(c);
  EXPECT_EQ(studies.count(), 2u);
  EXPECT_EQ(studies.closed_total(), 1u);
  EXPECT_EQ(studies.get(a), first_a) << "a stayed open";
  EXPECT_EQ(studies.opened_total(), 3u);
  studies.get(b);  // closed, so loaded again
  EXPECT_EQ(studies.opened_total(), 4u);
  EXPECT_THROW(studies.get("0123456789abcdef"), NotFound);
  const StudyRecord queued = store.create("ct.nii.gz");
  EXPECT_THROW(studies.get(queued.id), Conflict);
  EXPECT_THROW(studies.get_at(a, "ffffffffffffffff"), NotFound) << "another content version";
  EXPECT_EQ(studies.get_at(a, first_a->version), first_a);
}

}  // namespace
}  // namespace colonflat::server
