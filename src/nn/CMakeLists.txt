glamr_module(glamr_nn DEPS glamr_motion PRIVATE_DEPS ${TORCH_LIBRARIES})
