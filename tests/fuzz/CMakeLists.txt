# libFuzzer targets for the volume readers. Clang only: libFuzzer ships with Clang, not GCC.
# For coverage-guided fuzzing the library itself must be instrumented too: tests/fuzz/run.sh
# configures build-fuzz/ with -fsanitize=fuzzer-no-link and COLONFLAT_SANITIZE=ON for that.
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  set(COLONFLAT_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer)
  foreach(name fuzz_nifti fuzz_metaimage)
    add_executable(${name} ${name}.cpp fuzz_common.hpp)
    target_link_libraries(${name} PRIVATE colonflat_io)
    target_compile_options(${name} PRIVATE ${COLONFLAT_FUZZ_FLAGS})
    target_link_options(${name} PRIVATE ${COLONFLAT_FUZZ_FLAGS})
  endforeach()
  # Writes the seed corpora with the library's own writers (a normal main, no libFuzzer).
  add_executable(fuzz_seeds fuzz_seeds.cpp)
  target_link_libraries(fuzz_seeds PRIVATE colonflat_io)
  target_link_options(fuzz_seeds PRIVATE -fsanitize=address,undefined)
endif()
