// The YAML benchmark spec of glamr synth.
#include "fuzz/fuzz_util.h"
#include "synth/spec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  glamr::fuzz::Expect([&] { glamr::synth::ParseSynthSpec(text, "fuzz.yaml", glamr::fuzz::TempDir(), ""); });
  return 0;
}
