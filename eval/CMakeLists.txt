glamr_module(glamr_eval DEPS glamr_motion glamr_nn glamr_pipeline)
