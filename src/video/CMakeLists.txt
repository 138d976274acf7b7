# The camera's image motion from the video frames' background (OpenCV): the only module that
# tracks image features. Used by the glamr run step and by glamr eval's ablations.
glamr_module(glamr_video DEPS glamr_core PRIVATE_DEPS ${OpenCV_LIBS})
