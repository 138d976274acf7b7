glamr_module(glamr_body DEPS glamr_core)
# The default body's cache key includes a hash of the sources that build it, so that an edit
# to the builder never reads a body cached by the old code (cmake re-runs when they change).
set(body_builder_sources ${CMAKE_CURRENT_SOURCE_DIR}/default_body.cc ${CMAKE_CURRENT_SOURCE_DIR}/default_body.h
                         ${CMAKE_CURRENT_SOURCE_DIR}/body_model.cc ${CMAKE_CURRENT_SOURCE_DIR}/body_model.h)
set(body_builder_text "")
foreach(f ${body_builder_sources})
  file(READ ${f} t)
  string(APPEND body_builder_text "${t}")
endforeach()
string(SHA256 body_builder_sha "${body_builder_text}")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${body_builder_sources})
set_source_files_properties(default_body.cc PROPERTIES COMPILE_DEFINITIONS GLAMR_DEFAULT_BODY_SOURCE_SHA256="${body_builder_sha}")
