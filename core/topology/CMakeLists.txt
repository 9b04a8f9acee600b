colonflat_stage(topology PUBLIC colonflat_surface PRIVATE OpenMP::OpenMP_CXX)
