# The server's concurrency under ThreadSanitizer (scripts/build.sh tsan): the sources of the job
# runner, the export jobs, the exams' registration jobs, the study store, the render gate and the tile cache (and what they need), built with
# -fsanitize=thread, and their own tests. Small on purpose: the whole project under TSan would
# double CI's time, and these are the parts whose locks and states the tests force.
find_package(GTest REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
include(GoogleTest)
set(ROOT ${PROJECT_SOURCE_DIR})
add_executable(test_server_concurrency
  ${ROOT}/core/common/atomic_file.cpp
  ${ROOT}/server/http/iiif.cpp
  ${ROOT}/server/http/problem.cpp
  ${ROOT}/server/http/render_gate.cpp
  ${ROOT}/server/http/tile_cache.cpp
  ${ROOT}/server/jobs/export_jobs.cpp
  ${ROOT}/server/jobs/background_priority.cpp
  ${ROOT}/server/jobs/job_runner.cpp
  ${ROOT}/server/jobs/registration_jobs.cpp
  ${ROOT}/server/store/study_store.cpp
  ${ROOT}/tests/server/jobs/test_export_jobs.cpp
  ${ROOT}/tests/server/jobs/test_job_runner.cpp
  ${ROOT}/tests/server/jobs/test_registration_jobs.cpp
  ${ROOT}/tests/server/store/test_study_store.cpp
  ${ROOT}/tests/server/tiles/test_render_gate.cpp
  ${ROOT}/tests/server/tiles/test_tile_cache.cpp)
target_include_directories(test_server_concurrency PRIVATE ${ROOT})
target_link_libraries(test_server_concurrency PRIVATE PkgConfig::HTTPLIB SQLite::SQLite3
  nlohmann_json::nlohmann_json Threads::Threads GTest::gtest GTest::gtest_main)
gtest_discover_tests(test_server_concurrency DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS tsan)
