// Inspecting and stamping weights files of every network (`glamr model checksum`).
#include "src/core/checksum.h"
#include "src/core/error.h"
#include "src/nn/convae.h"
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

// Every network's weights file, by its format: load it (which verifies the checksum) or load
// and save it again (which stores one).
template <class Net> void LoadAs(const std::string& path) { Net::Load(path); }
template <class Net> void Resave(const std::string& path) {
  const Net n = Net::Load(path);
  n.Save(path, n.metadata());
}
struct Kind {
  const char* format;
  void (*load)(const std::string&);
  void (*resave)(const std::string&);
};
constexpr Kind kKinds[] = {{"glamr-infiller-v1", LoadAs<Infiller>, Resave<Infiller>},
                           {"glamr-trajpred-v1", LoadAs<TrajPredictor>, Resave<TrajPredictor>},
                           {"glamr-convae-v1", LoadAs<ConvAe>, Resave<ConvAe>}};

const Kind& KindOf(const WeightsFileInfo& info, const std::string& path) {
  for (const Kind& k : kKinds)
    if (info.format == k.format) return k;
  std::string known;
  for (const Kind& k : kKinds) known += std::string(known.empty() ? "" : ", ") + k.format;
  throw MakeError(path, ": unknown weights format '", info.format, "' (", known, ")");
}

}  // namespace

WeightsFileInfo InspectWeightsFile(const std::string& path) {
  const WeightsFileInfo info = ReadInfo(path);
  KindOf(info, path).load(path);
  return info;
}

std::string StampWeightsFile(const std::string& path) {
  const WeightsFileInfo info = InspectWeightsFile(path);
  if (info.has_checksum) return info.checksum;
  KindOf(info, path).resave(path);
  const WeightsFileInfo after = InspectWeightsFile(path);
  if (!after.has_checksum) throw MakeError(path, ": rewriting did not store a checksum");
  return after.checksum;
}

}  // namespace glamr::nn
