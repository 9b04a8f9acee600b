colonflat_stage(centerline PUBLIC colonflat_io PRIVATE OpenMP::OpenMP_CXX)
