glamr_module(glamr_pipeline DEPS glamr_nn_infer glamr_motion PRIVATE_DEPS Ceres::ceres)
