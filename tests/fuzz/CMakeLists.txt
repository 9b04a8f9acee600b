# libFuzzer targets for the file readers. Clang only: libFuzzer ships with Clang, not GCC.
# For coverage-guided fuzzing the library itself must be instrumented too: tests/fuzz/run.sh
# configures build-fuzz/ with -fsanitize=fuzzer-no-link and COLONFLAT_SANITIZE=ON for that.
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  # colonflat_study needs colonflat_centerline, which Clang before 16 cannot compile (a lambda
  # captures a structured binding, P1091). read_flat_mesh itself needs only colonflat_common,
  # so with an older Clang its one source is built on its own for the fuzz targets.
  if(CMAKE_CXX_COMPILER_VERSION VERSION_LESS 16)
    add_library(colonflat_fuzz_flat_mesh_file STATIC
      ${PROJECT_SOURCE_DIR}/core/study/flat_mesh_file.cpp)
    target_link_libraries(colonflat_fuzz_flat_mesh_file PUBLIC colonflat_common)
    set(COLONFLAT_FUZZ_STUDY colonflat_fuzz_flat_mesh_file)
  else()
    set(COLONFLAT_FUZZ_STUDY colonflat_study)
  endif()
  set(COLONFLAT_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer)
  # target:the library it reads with
  foreach(pair fuzz_nifti:colonflat_io fuzz_metaimage:colonflat_io fuzz_vtk:colonflat_surface
               fuzz_ply:colonflat_surface fuzz_flat_mesh:${COLONFLAT_FUZZ_STUDY})
    string(REPLACE ":" ";" pair ${pair})
    list(GET pair 0 name)
    list(GET pair 1 library)
    add_executable(${name} ${name}.cpp fuzz_common.hpp)
    target_link_libraries(${name} PRIVATE ${library} colonflat_io)
    target_compile_options(${name} PRIVATE ${COLONFLAT_FUZZ_FLAGS})
    target_link_options(${name} PRIVATE ${COLONFLAT_FUZZ_FLAGS})
  endforeach()
  # The multipart parser is one source of the server library, built on its own (no HTTP stack).
  add_executable(fuzz_multipart fuzz_multipart.cpp ${PROJECT_SOURCE_DIR}/server/dicomweb/multipart.cpp)
  target_include_directories(fuzz_multipart PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(fuzz_multipart PRIVATE colonflat_common)
  target_compile_options(fuzz_multipart PRIVATE ${COLONFLAT_FUZZ_FLAGS})
  target_link_options(fuzz_multipart PRIVATE ${COLONFLAT_FUZZ_FLAGS})
  # Writes the seed corpora with the library's own writers (a normal main, no libFuzzer).
  add_executable(fuzz_seeds fuzz_seeds.cpp)
  target_link_libraries(fuzz_seeds PRIVATE colonflat_io colonflat_surface ${COLONFLAT_FUZZ_STUDY})
  target_compile_definitions(fuzz_seeds PRIVATE
    COLONFLAT_GCA_DATA="${PROJECT_SOURCE_DIR}/tests/data/gca")
  target_link_options(fuzz_seeds PRIVATE -fsanitize=address,undefined)
endif()
