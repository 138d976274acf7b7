// A network weights file (.pt: zip + pickle + raw storages) read without LibTorch
// (ParseWeightsFile), its checksum verified and its tensors looked up as a network would.
#include "fuzz/fuzz_util.h"
#include "src/nn/weights_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  glamr::fuzz::Expect([&] {
    const glamr::nn::WeightsFileContents f = glamr::nn::ParseWeightsFile(data, size, "fuzz.pt");
    glamr::nn::VerifyWeightsFileChecksum(f, "fuzz.pt");
    for (const glamr::nn::NamedTensor& t : f.tensors) glamr::nn::FindTensor(f.tensors, t.name, t.shape, "fuzz.pt");
  });
  return 0;
}
