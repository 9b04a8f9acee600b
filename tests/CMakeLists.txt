# Tests mirror core/ and server/: one GoogleTest binary per folder, linked only to what that
# folder tests, each test registered with CTest.
find_package(GTest REQUIRED)
include(GoogleTest)

# LABEL: unit (also run under the sanitizers) or integration (whole pipeline / real processes).
function(colonflat_test_binary name dir label)
  file(GLOB SOURCES CONFIGURE_DEPENDS ${dir}/*.cpp)
  # The sanitizer build runs only the unit tests: it does not compile the others.
  if(NOT SOURCES OR (COLONFLAT_SANITIZE AND NOT label STREQUAL "unit"))
    return()
  endif()
  add_executable(${name} ${SOURCES})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    COLONFLAT_GCA_DATA="${PROJECT_SOURCE_DIR}/tests/data/gca"
    COLONFLAT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    COLONFLAT_CLI="$<TARGET_FILE:colonflat>"
    COLONFLAT_TEST_DATA_DIR="${CMAKE_BINARY_DIR}/test-data")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 LABELS ${label})
endfunction()

# tests/core/<stage>/ tests colonflat_<stage> (plus the phantom, the ground truth of most tests).
file(GLOB STAGE_DIRS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/core/*)
foreach(dir ${STAGE_DIRS})
  if(IS_DIRECTORY ${dir})
    get_filename_component(stage ${dir} NAME)
    set(label unit)
    if(stage STREQUAL "study")
      set(label integration)
    endif()
    colonflat_test_binary(test_${stage} ${dir} ${label} colonflat_${stage} colonflat_phantom DCMTK::DCMTK ZLIB::ZLIB)
  endif()
endforeach()
file(GLOB SERVER_DIRS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/server/*)
foreach(dir ${SERVER_DIRS})
  if(IS_DIRECTORY ${dir})
    get_filename_component(part ${dir} NAME)
    # cli and http start real processes and servers; the other parts are plain unit tests.
    set(label unit)
    if(part STREQUAL "cli" OR part STREQUAL "http")
      set(label integration)
    endif()
    colonflat_test_binary(test_server_${part} ${dir} ${label} colonflat_app)
    if(TARGET test_server_${part})
      add_dependencies(test_server_${part} colonflat)  # these tests run the executable
    endif()
  endif()
endforeach()
# Registration of the phantom's supine and prone scans: flattens both (the study cache), so an
# integration test, apart from the exam stage's unit tests.
colonflat_test_binary(test_exam_pairs ${CMAKE_CURRENT_SOURCE_DIR}/core/exam/pairs integration
  colonflat_exam colonflat_phantom DCMTK::DCMTK ZLIB::ZLIB)
colonflat_test_binary(test_deploy ${CMAKE_CURRENT_SOURCE_DIR}/deploy unit)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()

# The viewer in a real browser (Debian's Chromium through playwright-core from web/'s lockfile).
find_program(NODE_EXECUTABLE node)
if(COLONFLAT_SANITIZE)
  # the browser tests are integration tests: not run under the sanitizers
elseif(NODE_EXECUTABLE)
  add_test(NAME web.viewer COMMAND ${NODE_EXECUTABLE} --test --test-reporter=spec
           ${CMAKE_CURRENT_SOURCE_DIR}/web/viewer.test.mjs)
  set_tests_properties(web.viewer PROPERTIES LABELS integration TIMEOUT 900
    ENVIRONMENT "COLONFLAT_CLI=$<TARGET_FILE:colonflat>;COLONFLAT_TEST_OUTPUT=${CMAKE_BINARY_DIR}/test-output/web")
  add_test(NAME web.layout COMMAND ${NODE_EXECUTABLE} --test --test-reporter=spec
           ${CMAKE_CURRENT_SOURCE_DIR}/web/flat-layout.test.mjs)
  set_tests_properties(web.layout PROPERTIES LABELS unit TIMEOUT 60)
else()
  message(WARNING "node is missing: the browser tests of the viewer will not run")
endif()
