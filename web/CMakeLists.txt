# The viewer is plain HTML, CSS and ES modules: its build assembles web/src and the npm packages'
# distributed files (installed by scripts/install-deps.sh from the lockfile) into build/web,
# which `colonflat serve` serves at /.
file(GLOB_RECURSE WEB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*)
set(OSD_DIR ${CMAKE_CURRENT_SOURCE_DIR}/node_modules/openseadragon/build/openseadragon)
set(WEB_OUT ${CMAKE_BINARY_DIR}/web)
set(WEB_STAMP ${CMAKE_BINARY_DIR}/web.stamp)
if(EXISTS ${OSD_DIR}/openseadragon.min.js)
  set(OSD_COPY COMMAND ${CMAKE_COMMAND} -E copy_directory ${OSD_DIR} ${WEB_OUT}/vendor/openseadragon)
  set(OSD_DEPENDS ${OSD_DIR}/openseadragon.min.js)
else()
  message(WARNING "web: OpenSeadragon is not installed (run scripts/install-deps.sh): the viewer "
                  "will not show the flattened colon")
endif()
add_custom_command(OUTPUT ${WEB_STAMP}
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${WEB_OUT}
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${CMAKE_CURRENT_SOURCE_DIR}/src ${WEB_OUT}
  ${OSD_COPY}
  COMMAND ${CMAKE_COMMAND} -E touch ${WEB_STAMP}
  DEPENDS ${WEB_SOURCES} ${OSD_DEPENDS}
  COMMENT "Assembling the viewer in ${WEB_OUT}")
add_custom_target(colonflat_web ALL DEPENDS ${WEB_STAMP})
