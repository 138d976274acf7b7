# The camera's image motion from the video frames' background: the only module that tracks image
# features. OpenCV's core and imgproc only (pyramids, gradients; they add nothing measurable to a
# process's start); frames are decoded with stb_image and videos by the ffmpeg program, so that
# `glamr run` loads no image or video I/O library (imgcodecs and videoio: 0.14 s a process).
# Called by the glamr run step and by glamr eval's ablations.
glamr_module(glamr_video DEPS glamr_core PRIVATE_DEPS opencv_core opencv_imgproc PkgConfig::STB)
