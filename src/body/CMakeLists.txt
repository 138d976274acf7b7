glamr_module(glamr_body
  SOURCES body_model.cc default_body.cc body_io.cc
  DEPS glamr_core)
