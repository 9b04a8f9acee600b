# The application layer: the colonflat executable (CLI subcommands; later the HTTP service).
file(GLOB_RECURSE APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(colonflat ${APP_SOURCES})
target_link_libraries(colonflat PRIVATE colonflat_core CLI11::CLI11)
set_target_properties(colonflat PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
