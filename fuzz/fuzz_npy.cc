// .npy bytes (ParseNpy) and the same bytes as an .npz archive (NpzReader, every member, and the
// conversions readers apply).
#include <vector>

#include "fuzz/fuzz_util.h"
#include "src/core/npy.h"
#include "src/core/validate.h"

namespace {
void Use(const glamr::NdArray& a) {
  if (a.dtype == glamr::DType::kUnicode) {
    a.AsString();
    return;
  }
  a.As<double>();
  glamr::RequireFiniteArray(a, "fuzz");
  if (a.ndim() >= 1) a.ToMatrixXd();
  if (a.ndim() >= 2) a.ToMatricesXd();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  glamr::fuzz::Expect([&] { Use(glamr::ParseNpy(std::vector<uint8_t>(data, data + size), "fuzz.npy")); });
  const std::string path = glamr::fuzz::WriteTemp("x.npz", data, size);
  glamr::fuzz::Expect([&] {
    const glamr::NpzReader r(path);
    for (const std::string& n : r.Names()) glamr::fuzz::Expect([&] { Use(r.Get(n)); });
  });
  return 0;
}
