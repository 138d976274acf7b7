// Inspecting and stamping weights files of either network (`glamr model checksum`).
#include "src/core/checksum.h"
#include "src/core/error.h"
#include "src/nn/infiller.h"
#include "src/nn/nn_common.h"
#include "src/nn/nn_common_torch.h"
#include "src/nn/trajpred.h"

namespace glamr::nn {
namespace {

WeightsFileInfo ReadInfo(const std::string& path) {
  torch::serialize::InputArchive archive;
  LoadArchive(path, &archive);
  WeightsFileInfo info;
  info.format = ReadArchiveString(archive, "format", path);
  c10::IValue v;
  if (archive.try_read(kWeightsChecksumKey, v) && v.isString()) {
    info.has_checksum = true;
    info.checksum = v.toStringRef();
  }
  return info;
}

}  // namespace

WeightsFileInfo InspectWeightsFile(const std::string& path) {
  const WeightsFileInfo info = ReadInfo(path);
  // Loading as the network recomputes and compares the checksum.
  if (info.format == "glamr-infiller-v1") Infiller::Load(path);
  else if (info.format == "glamr-trajpred-v1") TrajPredictor::Load(path);
  else throw MakeError(path, ": unknown weights format '", info.format, "' (glamr-infiller-v1 or glamr-trajpred-v1)");
  return info;
}

std::string StampWeightsFile(const std::string& path) {
  const WeightsFileInfo info = InspectWeightsFile(path);
  if (info.has_checksum) return info.checksum;
  if (info.format == "glamr-infiller-v1") {
    const Infiller inf = Infiller::Load(path);
    inf.Save(path, inf.metadata());
  } else {
    const TrajPredictor p = TrajPredictor::Load(path);
    p.Save(path, p.metadata());
  }
  const WeightsFileInfo after = InspectWeightsFile(path);
  if (!after.has_checksum) throw MakeError(path, ": rewriting did not store a checksum");
  return after.checksum;
}

}  // namespace glamr::nn
