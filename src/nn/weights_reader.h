// Torch-free reader of the networks' weights files (.pt written by SaveWeightsFile in
// nn_common_torch.h): a zip archive holding PREFIX/data.pkl (a pickle of one object whose state
// is a dict of strings and float32 tensors) and PREFIX/data/KEY (the tensors' raw storages).
// Only the pickle subset those files use is understood; anything else is rejected with an error
// naming the file. Used by the inference side of src/nn (Infiller::Load, TrajPredictor::Load)
// so that programs running the networks need not link LibTorch.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace glamr::nn {

// A float32 tensor, row-major (contiguous) whatever its strides were on disk.
struct NamedTensor {
  std::string name;
  std::vector<int64_t> shape;
  std::vector<float> data;

  int64_t numel() const;
  std::string ShapeString() const;  // "[3, 4]"
};
using NamedTensors = std::vector<NamedTensor>;

struct WeightsFileContents {
  std::string format, config, metadata;
  bool has_checksum = false;
  std::string checksum;  // the stored field (8 hex digits) when has_checksum
  NamedTensors tensors;  // the "net." tensors in file order (module order), prefix removed
};

// Reads a weights file without LibTorch. Throws glamr::Error naming the path when it is not a
// readable zip archive, its pickle uses anything outside the supported subset, a tensor is not
// float32 or lies outside its storage, or a field is missing; never reads out of bounds.
// Verifies nothing about the network; see VerifyWeightsFileChecksum.
WeightsFileContents ReadWeightsFileNoTorch(const std::string& path);
// The same from bytes already in memory (`path` names them in errors).
WeightsFileContents ParseWeightsFile(const void* data, size_t size, const std::string& path);

// CRC-32 of `texts` then of the name and float32 bytes of every tensor, in order: the same
// number as WeightsChecksum (nn_common_torch.h) of the module the tensors came from.
uint32_t NamedTensorsChecksum(const NamedTensors& tensors, const std::vector<std::string>& texts);
// Checks a stored checksum against `actual` (stored: nullptr when the file has none): throws
// naming the path on a mismatch; warns once per path when there is none. The one check both
// readers (torch and torch-free) apply.
void CheckStoredWeightsChecksum(const std::string* stored, uint32_t actual, const std::string& path);
// Verifies the file's stored checksum over its format, config, metadata and tensors.
void VerifyWeightsFileChecksum(const WeightsFileContents& file, const std::string& path);

// The named tensor of `tensors` with exactly `shape`; throws "PATH: tensor 'net.NAME' is
// missing" or "... has shape [..], the network expects [..]".
const NamedTensor& FindTensor(const NamedTensors& tensors, const std::string& name, const std::vector<int64_t>& shape,
                              const std::string& path);

}  // namespace glamr::nn
