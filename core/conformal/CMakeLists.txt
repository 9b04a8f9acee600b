# CHOLMOD (SuiteSparse 5, Debian) ships neither pkg-config nor CMake files: find it by hand.
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
colonflat_stage(conformal PUBLIC colonflat_surface PRIVATE ${CHOLMOD_LIBRARY} OpenMP::OpenMP_CXX)
get_target_property(CONFORMAL_TYPE colonflat_conformal TYPE)
if(CONFORMAL_TYPE STREQUAL "STATIC_LIBRARY")
  target_include_directories(colonflat_conformal PRIVATE ${CHOLMOD_INCLUDE_DIR})
endif()
