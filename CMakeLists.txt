cmake_minimum_required(VERSION 3.25)
project(colonflat VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(COLONFLAT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(COLONFLAT_BENCH "Build the benchmarks in bench/" ON)
# ThreadSanitizer build of the server's concurrency parts only (tests/tsan): the job runner, the
# store's transitions, the render gate and the tile cache with their tests, nothing else.
option(COLONFLAT_TSAN "Build only the ThreadSanitizer tests of the server's concurrency" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)
if(COLONFLAT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(COLONFLAT_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
  enable_testing()
  add_subdirectory(tests/tsan)
  return()
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(ZLIB REQUIRED)
find_package(DCMTK REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenMP REQUIRED)
find_package(Threads REQUIRED)

add_subdirectory(core)
add_subdirectory(server)
add_subdirectory(web)

enable_testing()
add_subdirectory(tests)
if(COLONFLAT_BENCH AND NOT COLONFLAT_SANITIZE)
  add_subdirectory(bench)
endif()
