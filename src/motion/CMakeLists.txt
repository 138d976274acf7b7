find_package(Threads REQUIRED)  # motion matching scans the library on several threads
glamr_module(glamr_motion DEPS glamr_body ${OpenCV_LIBS} Threads::Threads)
