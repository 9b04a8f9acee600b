# The library: every algorithm of the pipeline, one folder per stage.
file(GLOB_RECURSE CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(colonflat_core STATIC ${CORE_SOURCES})
target_include_directories(colonflat_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(colonflat_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE ZLIB::ZLIB DCMTK::DCMTK OpenMP::OpenMP_CXX Threads::Threads)
