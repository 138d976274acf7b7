// `glamr model checksum FILE... [--write]`: verifies the weights checksum of network files and,
// with --write, stamps files written before checksums existed (the same weights, rewritten).
#include <cstdio>
#include <memory>

#include "src/cli/registry.h"
#include "src/core/error.h"
#include "src/nn/nn_common.h"

namespace glamr::cli {
namespace {

struct ModelChecksumArgs {
  std::vector<std::string> files;
  bool write = false;
};

int RunModelChecksum(const ModelChecksumArgs& a) {
  int missing = 0;
  for (const std::string& f : a.files) {
    const nn::WeightsFileInfo info = nn::InspectWeightsFile(f);
    if (info.has_checksum) {
      std::printf("%s: %s, checksum %s ok\n", f.c_str(), info.format.c_str(), info.checksum.c_str());
    } else if (a.write) {
      const std::string crc = nn::StampWeightsFile(f);
      std::printf("%s: %s, checksum %s written\n", f.c_str(), info.format.c_str(), crc.c_str());
    } else {
      std::printf("%s: %s, no checksum (add one with --write)\n", f.c_str(), info.format.c_str());
      ++missing;
    }
  }
  return missing > 0 ? 1 : 0;
}

void RegisterModelCommands(CLI::App& app) {
  CLI::App* model = app.add_subcommand("model", "Network weights files: verify and stamp their checksums");
  model->require_subcommand(1);
  auto a = std::make_shared<ModelChecksumArgs>();
  CLI::App* c = model->add_subcommand("checksum", "Verify the weights checksum of .pt files (exit 1 when one has none); --write adds it");
  c->add_option("FILE", a->files, "Weights files (.pt of glamr train infiller|trajpred)")->required()->check(CLI::ExistingFile);
  c->add_flag("--write", a->write, "Rewrite files without a checksum with one (same weights; a mismatching file is an error)");
  c->callback([a] {
    if (RunModelChecksum(*a) != 0) throw CLI::RuntimeError(1);
  });
}

const CommandRegistrar kRegisterModel(95, RegisterModelCommands);

}  // namespace
}  // namespace glamr::cli
