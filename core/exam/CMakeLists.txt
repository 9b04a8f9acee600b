colonflat_stage(exam PUBLIC colonflat_study)
