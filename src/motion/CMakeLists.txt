glamr_module(glamr_motion DEPS glamr_body ${OpenCV_LIBS})
