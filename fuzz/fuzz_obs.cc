// obs.npz of a benchmark sequence, or imported estimates (docs/estimates-format.md).
#include "fuzz/fuzz_util.h"
#include "src/glamr/observations.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = glamr::fuzz::WriteTemp("obs.npz", data, size);
  glamr::fuzz::Expect([&] { glamr::LoadObservations(path); });
  return 0;
}
