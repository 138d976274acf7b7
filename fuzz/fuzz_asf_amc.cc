// An ASF skeleton and an AMC motion in one input, split at the first line "#AMC" (inputs
// without it are an ASF with an empty AMC).
#include "fuzz/fuzz_util.h"
#include "src/motion/asf_amc.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const size_t cut = text.find("\n#AMC\n");
  const std::string asf = text.substr(0, cut);
  const std::string amc = cut == std::string::npos ? std::string() : text.substr(cut + 6);
  const std::string asf_path =
      glamr::fuzz::WriteTemp("x.asf", reinterpret_cast<const uint8_t*>(asf.data()), asf.size());
  const std::string amc_path =
      glamr::fuzz::WriteTemp("x.amc", reinterpret_cast<const uint8_t*>(amc.data()), amc.size());
  glamr::fuzz::Expect([&] {
    glamr::SourceMotion m = glamr::ReadAsfAmc(asf_path, amc_path);
    glamr::SourceWorldPositions(m);
    glamr::ResampleSource(m, 30.0);
  });
  return 0;
}
