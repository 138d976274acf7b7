// BVH text: parse, then what import does next with a parsed motion (blank-frame trimming,
// forward kinematics, resampling to 30 fps).
#include "fuzz/fuzz_util.h"
#include "src/motion/bvh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  glamr::fuzz::Expect([&] {
    glamr::SourceMotion m = glamr::ParseBvh(text, "fuzz.bvh");
    glamr::SourceWorldPositions(m);
    glamr::TrimBlankFrames(&m);
    glamr::ResampleSource(m, 30.0);
  });
  return 0;
}
