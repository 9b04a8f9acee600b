colonflat_stage(coverage PUBLIC colonflat_centerline PRIVATE OpenMP::OpenMP_CXX)
