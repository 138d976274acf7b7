glamr_module(glamr_pipeline DEPS glamr_nn glamr_motion PRIVATE_DEPS Ceres::ceres)
