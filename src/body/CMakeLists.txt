glamr_module(glamr_body DEPS glamr_core)
