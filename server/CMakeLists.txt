# The application layer: HTTP service, jobs, storage and the CLI, as a library (tested by
# tests/server/) and the colonflat executable around it. Holds no geometry: it calls core/.
file(GLOB_RECURSE APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM APP_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(colonflat_app STATIC ${APP_SOURCES})
target_include_directories(colonflat_app PUBLIC ${PROJECT_SOURCE_DIR})
# Debian's cpp-httplib is a compiled library: its pkg-config flags must be used as they are, or
# our view of its classes differs from the library's (its headers switch members on macros).
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
pkg_check_modules(CRYPTO REQUIRED IMPORTED_TARGET libcrypto)  # SHA-256 of content versions
find_package(SQLite3 REQUIRED)
target_link_libraries(colonflat_app PUBLIC colonflat_core CLI11::CLI11 PkgConfig::HTTPLIB
  SQLite::SQLite3 PkgConfig::LIBZIP PkgConfig::CRYPTO Threads::Threads)
add_executable(colonflat main.cpp)
target_link_libraries(colonflat PRIVATE colonflat_app)
set_target_properties(colonflat PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
# Where the viewer's built files are (see web/CMakeLists.txt); deployments set COLONFLAT_WEB_DIR.
target_compile_definitions(colonflat_app PRIVATE COLONFLAT_WEB_DIR="${CMAKE_BINARY_DIR}/web")
