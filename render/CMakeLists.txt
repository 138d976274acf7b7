# Off-screen rendering. OSMesa and EGL are opened with dlopen at run time (so a system without
# one still runs with the other): only their headers are used here, never their libraries.
glamr_module(glamr_render
  DEPS glamr_motion ${OpenCV_LIBS}
  PRIVATE_DEPS TinyGLTF::TinyGLTF ${CMAKE_DL_LIBS})
target_include_directories(glamr_render SYSTEM PRIVATE ${OSMESA_INCLUDE_DIRS} ${EGL_INCLUDE_DIRS})
