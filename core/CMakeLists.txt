# The library: one static library per pipeline stage, each built from its folder. The link
# dependencies below are the allowed data flow: a stage sees only the stages it names.
function(colonflat_stage name)
  cmake_parse_arguments(STAGE "" "" "PUBLIC;PRIVATE" ${ARGN})
  file(GLOB STAGE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  if(NOT STAGE_SOURCES)  # a stage still made of headers only
    add_library(colonflat_${name} INTERFACE)
    target_include_directories(colonflat_${name} INTERFACE ${PROJECT_SOURCE_DIR})
    target_link_libraries(colonflat_${name} INTERFACE ${STAGE_PUBLIC})
    set_property(GLOBAL APPEND PROPERTY COLONFLAT_STAGES colonflat_${name})
    return()
  endif()
  add_library(colonflat_${name} STATIC ${STAGE_SOURCES})
  target_include_directories(colonflat_${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(colonflat_${name} PUBLIC ${STAGE_PUBLIC} PRIVATE ${STAGE_PRIVATE})
  set_property(GLOBAL APPEND PROPERTY COLONFLAT_STAGES colonflat_${name})
endfunction()

colonflat_stage(common PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
colonflat_stage(io PUBLIC colonflat_common PRIVATE ZLIB::ZLIB DCMTK::DCMTK)
colonflat_stage(phantom PUBLIC colonflat_io PRIVATE OpenMP::OpenMP_CXX)

# Stages of later issues register here as their folders appear.
foreach(stage segmentation centerline surface topology conformal camera coverage render study exam)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/CMakeLists.txt)
    include(${CMAKE_CURRENT_SOURCE_DIR}/${stage}/CMakeLists.txt)
  endif()
endforeach()

get_property(ALL_STAGES GLOBAL PROPERTY COLONFLAT_STAGES)
add_library(colonflat_core INTERFACE)
target_link_libraries(colonflat_core INTERFACE ${ALL_STAGES})
