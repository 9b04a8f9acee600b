find_package(OpenMesh REQUIRED)
colonflat_stage(surface PUBLIC colonflat_io OpenMeshCore PRIVATE OpenMP::OpenMP_CXX)
