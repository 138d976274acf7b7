// AMASS .npz archives: read, resample to 30 fps, ground.
#include "fuzz/fuzz_util.h"
#include "src/body/default_body.h"
#include "src/motion/amass.h"
#include "src/motion/clip_io.h"

// Grounding reads the default body, which a fresh machine builds on first use (about 10 s under
// the sanitizers, no cache for this compiler yet): built here, outside libFuzzer's per-input
// timeout.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  glamr::DefaultBodyModel();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = glamr::fuzz::WriteTemp("x.npz", data, size);
  glamr::fuzz::Expect([&] { glamr::ReadAmassNpz(path, 30.0); });
  // The same bytes as a clip of a motion library.
  glamr::fuzz::Expect([&] { glamr::ReadClipNpz(path); });
  return 0;
}
