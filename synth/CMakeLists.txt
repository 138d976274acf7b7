# Benchmark generation; the only user of Embree (kept out of public headers).
glamr_module(glamr_synth
  DEPS glamr_render glamr_eval glamr_motion glamr_body ${OpenCV_LIBS}
  PRIVATE_DEPS embree)
