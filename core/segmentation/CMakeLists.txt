colonflat_stage(segmentation PUBLIC colonflat_io PRIVATE OpenMP::OpenMP_CXX)
