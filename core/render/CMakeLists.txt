# The render stage: GPU ray casting through headless EGL and OpenGL 4.5, a CPU reference of the
# same ray cast, and image encoding. libEGL is opened at run time (dlopen) rather than linked,
# so that a machine without it still runs the product, on the CPU reference: only EGL's and
# GL's headers are needed here.
find_package(OpenGL REQUIRED COMPONENTS EGL)
# Debian's OpenImageIOConfig.cmake names tools and Python modules of packages we do not install
# (openimageio-tools, python3-imath) and fails: pkg-config instead.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
colonflat_stage(render PUBLIC colonflat_io
  PRIVATE PkgConfig::OIIO OpenMP::OpenMP_CXX ${CMAKE_DL_LIBS})
target_include_directories(colonflat_render PRIVATE ${OPENGL_EGL_INCLUDE_DIRS} ${OPENGL_INCLUDE_DIR})
# The GLSL is read at run time; installed deployments point COLONFLAT_SHADER_DIR (environment)
# elsewhere.
target_compile_definitions(colonflat_render PRIVATE
  COLONFLAT_SHADER_DIR="${PROJECT_SOURCE_DIR}/shaders")
