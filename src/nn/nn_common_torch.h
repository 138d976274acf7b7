// LibTorch helpers shared by the networks of src/nn. Internal: include it only from
// src/nn/*.cc, never from a public header (other modules do not see LibTorch).
#pragma once

#include <torch/torch.h>

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "src/core/error.h"
#include "src/nn/weights_reader.h"

namespace glamr::nn {

// Sinusoidal code (base 10000) of frame indices: (...) -> (..., dim), interleaved sin/cos as
// FrameIndexEncoding in nn_common.h. dim must be even.
torch::Tensor FrameIndexCode(const torch::Tensor& frame_index, int64_t dim);

// 6D rotation features (c0, c1) <-> rotation matrices: (..., 6) <-> (..., 3, 3).
torch::Tensor SixDToMatrix(const torch::Tensor& d6);
torch::Tensor MatrixTo6D(const torch::Tensor& R);

// KL(q || p) of diagonal Gaussians given by mean and log-variance, per dimension (same shape
// as the inputs); GaussianKl sums it over the last dim.
torch::Tensor GaussianKlPerDim(const torch::Tensor& mu_q, const torch::Tensor& logvar_q, const torch::Tensor& mu_p,
                               const torch::Tensor& logvar_p);
torch::Tensor GaussianKl(const torch::Tensor& mu_q, const torch::Tensor& logvar_q, const torch::Tensor& mu_p,
                         const torch::Tensor& logvar_p);

// Row-major float32 copy of an Eigen matrix (rows x cols), and back (a 2-D tensor).
torch::Tensor ToTensor(const Eigen::MatrixXd& m);
Eigen::MatrixXd ToEigen(const torch::Tensor& t);

// Archives on disk: written atomically; reading throws glamr::Error naming the path.
void SaveArchive(torch::serialize::OutputArchive& archive, const std::string& path);
void LoadArchive(const std::string& path, torch::serialize::InputArchive* archive);
// A string field of an archive; throws naming path and key when absent or not a string.
std::string ReadArchiveString(torch::serialize::InputArchive& archive, const std::string& key,
                              const std::string& path);
// Copies every parameter and buffer of `module` into / out of `archive` under `prefix`.
void WriteModule(const torch::nn::Module& module, const std::string& prefix, torch::serialize::OutputArchive* archive);
// Every parameter and buffer of `module` in module order (parameters, then buffers), float32:
// what a weights file stores under "net.". CopyIntoModule copies them back (every tensor of the
// module must be there with its shape; errors name `where`).
NamedTensors ModuleTensors(const torch::nn::Module& module);
void CopyIntoModule(const NamedTensors& tensors, const std::string& where, torch::nn::Module* module);
// The checksum of a network: CRC-32 of the name and float32 bytes of every parameter and
// buffer of `module` (in module order) and of `texts` (format, config, metadata). Save writes it
// as the string field kWeightsChecksumKey; Load recomputes it from what it read.
extern const char* const kWeightsChecksumKey;
uint32_t WeightsChecksum(const torch::nn::Module& module, const std::vector<std::string>& texts);
// Throws naming the path when the archive's stored checksum differs from `actual` (flipped
// bytes); when the archive has none (written before checksums) it warns once per path.
void VerifyWeightsChecksum(torch::serialize::InputArchive& archive, uint32_t actual, const std::string& path);
// Throws naming the path and the tensor when one is missing or has another shape.
void ReadModule(torch::serialize::InputArchive& archive, const std::string& prefix, const std::string& path,
                torch::nn::Module* module);

// The weights file of every network (infiller, trajectory predictor, ConvAE): string fields
// "format", "config" (JSON) and "metadata", the module's tensors under "net." and the checksum
// of all of them (kWeightsChecksumKey). Written atomically.
void SaveWeightsFile(const torch::nn::Module& net, const std::string& format, const std::string& config,
                     const std::string& metadata, const std::string& path);
// Opens a weights file into `archive` and returns its config text; throws "PATH: not WHAT
// (field 'format' is not 'FORMAT')" for any other file.
std::string OpenWeightsFile(const std::string& path, const std::string& format, const std::string& what,
                            torch::serialize::InputArchive* archive);
// Reads the module's tensors from an opened file into `net`, verifies the checksum
// (VerifyWeightsChecksum) and returns the metadata.
std::string ReadWeightsFileModule(torch::serialize::InputArchive& archive, const std::string& format, const std::string& config,
                                  const std::string& path, torch::nn::Module* net);
// Runs `read` (a network's Load): a damaged file can make torch's reader and its containers
// throw anywhere, not only in LoadArchive; those become a glamr::Error naming the file.
template <class T, class F>
T GuardedWeightsRead(const std::string& path, F read) {
  try {
    return read();
  } catch (const Error&) {
    throw;
  } catch (const c10::Error& e) {
    throw MakeError(path, ": damaged weights file (", e.what_without_backtrace(), ")");
  } catch (const std::exception& e) {
    throw MakeError(path, ": damaged weights file (", e.what(), ")");
  }
}

// Training checkpoints (infiller, ConvAE): "format", "config", the module under "net.", the
// optimizer's state under "optimizer", a JSON "state" and named string fields. Written
// atomically.
void SaveTrainingCheckpoint(const std::string& path, const std::string& format, const std::string& config,
                            const torch::nn::Module& net, const torch::optim::Optimizer& optimizer, const std::string& state_json,
                            const std::vector<std::pair<std::string, std::string>>& texts);
// Reads one into `net` and `optimizer` after checking format (`what` names it in the error) and
// config (another configuration is an error that says to use another --work-dir or
// --no-resume); `archive` keeps the file open for its "state" and string fields.
void LoadTrainingCheckpoint(const std::string& path, const std::string& format, const std::string& what,
                            const std::string& config, torch::nn::Module* net, torch::optim::Optimizer* optimizer,
                            torch::serialize::InputArchive* archive);

}  // namespace glamr::nn
