# Unit tests mirror core/ and server/; one GoogleTest binary, each test registered with CTest.
find_package(GTest REQUIRED)
include(GoogleTest)
file(GLOB_RECURSE TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(colonflat_tests ${TEST_SOURCES})
target_link_libraries(colonflat_tests PRIVATE colonflat_core GTest::gtest GTest::gtest_main ZLIB::ZLIB DCMTK::DCMTK)
target_compile_definitions(colonflat_tests PRIVATE
  COLONFLAT_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
  COLONFLAT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  COLONFLAT_CLI="$<TARGET_FILE:colonflat>"
  COLONFLAT_TEST_DATA_DIR="${CMAKE_BINARY_DIR}/test-data")
add_dependencies(colonflat_tests colonflat)
gtest_discover_tests(colonflat_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
