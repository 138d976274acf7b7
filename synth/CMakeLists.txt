# Benchmark generation; the only user of Embree (kept out of public headers).
glamr_module(glamr_synth
  DEPS glamr_render glamr_eval glamr_motion glamr_body ${OpenCV_LIBS}
  PRIVATE_DEPS embree)
# The embedded default motion (committed clips, scenes/motion/README.md), found in the source tree.
target_compile_definitions(glamr_synth PRIVATE GLAMR_DEFAULT_MOTION_DIR="${PROJECT_SOURCE_DIR}/scenes/motion")
