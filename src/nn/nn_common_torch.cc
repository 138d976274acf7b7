#include "src/nn/nn_common_torch.h"

#include <cmath>
#include <map>
#include <sstream>

#include "src/core/checksum.h"
#include "src/core/error.h"
#include "src/core/validate.h"
#include "src/core/fs.h"
#include "src/nn/nn_common.h"

namespace glamr::nn {

torch::Tensor FrameIndexCode(const torch::Tensor& frame_index, int64_t dim) {
  if (dim <= 0 || dim % 2 != 0) throw MakeError("FrameIndexCode: dim ", dim, " must be positive and even");
  const torch::Tensor k = torch::arange(dim / 2, torch::kFloat32);
  const torch::Tensor w = torch::exp(k * (-2.0 * std::log(10000.0) / static_cast<double>(dim)));
  const torch::Tensor a = frame_index.to(torch::kFloat32).unsqueeze(-1) * w;  // (..., dim/2)
  return torch::stack({torch::sin(a), torch::cos(a)}, -1).flatten(-2);         // interleaved
}

torch::Tensor SixDToMatrix(const torch::Tensor& d6) {
  const torch::Tensor a1 = d6.narrow(-1, 0, 3), a2 = d6.narrow(-1, 3, 3);
  const torch::Tensor b1 = torch::nn::functional::normalize(a1, torch::nn::functional::NormalizeFuncOptions().dim(-1));
  torch::Tensor b2 = a2 - (b1 * a2).sum(-1, true) * b1;
  b2 = torch::nn::functional::normalize(b2, torch::nn::functional::NormalizeFuncOptions().dim(-1));
  const torch::Tensor b3 = torch::cross(b1, b2, -1);
  return torch::stack({b1, b2, b3}, -1);  // columns
}

torch::Tensor MatrixTo6D(const torch::Tensor& R) {
  return torch::cat({R.select(-1, 0), R.select(-1, 1)}, -1);
}

torch::Tensor GaussianKlPerDim(const torch::Tensor& mu_q, const torch::Tensor& logvar_q, const torch::Tensor& mu_p,
                               const torch::Tensor& logvar_p) {
  const torch::Tensor d = mu_q - mu_p;
  return 0.5 * (logvar_p - logvar_q + (torch::exp(logvar_q) + d * d) * torch::exp(-logvar_p) - 1.0);
}

torch::Tensor GaussianKl(const torch::Tensor& mu_q, const torch::Tensor& logvar_q, const torch::Tensor& mu_p,
                         const torch::Tensor& logvar_p) {
  return GaussianKlPerDim(mu_q, logvar_q, mu_p, logvar_p).sum(-1);
}

torch::Tensor ToTensor(const Eigen::MatrixXd& m) {
  const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> f = m.cast<float>();
  return torch::from_blob(const_cast<float*>(f.data()), {f.rows(), f.cols()}, torch::kFloat32).clone();
}

Eigen::MatrixXd ToEigen(const torch::Tensor& t) {
  if (t.dim() != 2) throw MakeError("ToEigen: expected a 2-D tensor, got ", t.dim(), " dimensions");
  const torch::Tensor c = t.detach().to(torch::kFloat32).contiguous();
  Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> m(c.data_ptr<float>(), c.size(0),
                                                                                           c.size(1));
  return m.cast<double>();
}

void SaveArchive(torch::serialize::OutputArchive& archive, const std::string& path) {
  std::ostringstream os;
  archive.save_to(os);
  AtomicWriteFile(path, os.str());
}

void LoadArchive(const std::string& path, torch::serialize::InputArchive* archive) {
  const std::vector<uint8_t> bytes = ReadFileBytes(path);
  try {
    archive->load_from(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  } catch (const c10::Error& e) {
    throw MakeError(path, ": not a readable torch archive (", e.what_without_backtrace(), ")");
  } catch (const std::exception& e) {  // a damaged file can fail anywhere in the reader
    throw MakeError(path, ": not a readable torch archive (", e.what(), ")");
  }
}

std::string ReadArchiveString(torch::serialize::InputArchive& archive, const std::string& key, const std::string& path) {
  c10::IValue v;
  if (!archive.try_read(key, v) || !v.isString()) throw MakeError(path, ": field '", key, "' is missing or not a string");
  return v.toStringRef();
}

void WriteModule(const torch::nn::Module& module, const std::string& prefix, torch::serialize::OutputArchive* archive) {
  for (const auto& p : module.named_parameters()) archive->write(prefix + p.key(), p.value().detach());
  for (const auto& b : module.named_buffers()) archive->write(prefix + b.key(), b.value().detach(), /*is_buffer=*/true);
}

void ReadModule(torch::serialize::InputArchive& archive, const std::string& prefix, const std::string& path,
                torch::nn::Module* module) {
  torch::NoGradGuard no_grad;
  auto load = [&](const std::string& key, torch::Tensor& dst, bool is_buffer) {
    torch::Tensor src;
    if (!archive.try_read(prefix + key, src, is_buffer))
      throw MakeError(path, ": tensor '", prefix + key, "' is missing (checkpoint of another network or size?)");
    if (src.sizes() != dst.sizes()) {
      std::ostringstream a, b;
      a << src.sizes();
      b << dst.sizes();
      throw MakeError(path, ": tensor '", prefix + key, "' has shape ", a.str(), ", the network expects ", b.str());
    }
    dst.copy_(src);
  };
  for (auto& p : module->named_parameters()) load(p.key(), p.value(), false);
  for (auto& b : module->named_buffers()) load(b.key(), b.value(), true);
}

}  // namespace glamr::nn

namespace glamr::nn {

void SetNumThreads(int threads) {
  if (threads < 1) throw MakeError("SetNumThreads: ", threads, " threads");
  torch::set_num_threads(threads);
}

const char* const kWeightsChecksumKey = "weights_crc32";

NamedTensors ModuleTensors(const torch::nn::Module& module) {
  NamedTensors out;
  auto add = [&](const std::string& name, const torch::Tensor& v) {
    const torch::Tensor c = v.detach().to(torch::kCPU, torch::kFloat32).contiguous();
    NamedTensor t;
    t.name = name;
    t.shape.assign(c.sizes().begin(), c.sizes().end());
    t.data.assign(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
    out.push_back(std::move(t));
  };
  for (const auto& p : module.named_parameters()) add(p.key(), p.value());
  for (const auto& b : module.named_buffers()) add(b.key(), b.value());
  return out;
}

void CopyIntoModule(const NamedTensors& tensors, const std::string& where, torch::nn::Module* module) {
  torch::NoGradGuard no_grad;
  std::map<std::string, const NamedTensor*> by_name;
  for (const NamedTensor& t : tensors) by_name[t.name] = &t;
  auto copy = [&](const std::string& name, torch::Tensor& dst) {
    const auto it = by_name.find(name);
    if (it == by_name.end()) throw MakeError(where, ": tensor '", name, "' is missing");
    const NamedTensor& t = *it->second;
    if (std::vector<int64_t>(dst.sizes().begin(), dst.sizes().end()) != t.shape)
      throw MakeError(where, ": tensor '", name, "' has shape ", t.ShapeString(), ", the network expects another");
    dst.copy_(torch::from_blob(const_cast<float*>(t.data.data()), dst.sizes(), torch::kFloat32));
  };
  for (auto& p : module->named_parameters()) copy(p.key(), p.value());
  for (auto& b : module->named_buffers()) copy(b.key(), b.value());
}

uint32_t WeightsChecksum(const torch::nn::Module& module, const std::vector<std::string>& texts) {
  return NamedTensorsChecksum(ModuleTensors(module), texts);
}

void VerifyWeightsChecksum(torch::serialize::InputArchive& archive, uint32_t actual, const std::string& path) {
  c10::IValue v;
  const bool has = archive.try_read(kWeightsChecksumKey, v) && v.isString();
  const std::string stored = has ? v.toStringRef() : "";
  CheckStoredWeightsChecksum(has ? &stored : nullptr, actual, path);
}

void SaveWeightsFile(const torch::nn::Module& net, const std::string& format, const std::string& config,
                     const std::string& metadata, const std::string& path) {
  torch::serialize::OutputArchive archive;
  archive.write("format", c10::IValue(format));
  archive.write("config", c10::IValue(config));
  archive.write("metadata", c10::IValue(metadata));
  WriteModule(net, "net.", &archive);
  archive.write(kWeightsChecksumKey, c10::IValue(Crc32Hex(WeightsChecksum(net, {format, config, metadata}))));
  SaveArchive(archive, path);
}

std::string OpenWeightsFile(const std::string& path, const std::string& format, const std::string& what,
                            torch::serialize::InputArchive* archive) {
  LoadArchive(path, archive);
  c10::IValue fmt;
  if (!archive->try_read("format", fmt) || !fmt.isString() || fmt.toStringRef() != format)
    throw MakeError(path, ": not ", what, " (field 'format' is not '", format, "')");
  return ReadArchiveString(*archive, "config", path);
}

std::string ReadWeightsFileModule(torch::serialize::InputArchive& archive, const std::string& format, const std::string& config,
                                  const std::string& path, torch::nn::Module* net) {
  ReadModule(archive, "net.", path, net);
  std::string metadata = ReadArchiveString(archive, "metadata", path);
  VerifyWeightsChecksum(archive, WeightsChecksum(*net, {format, config, metadata}), path);
  return metadata;
}

void SaveTrainingCheckpoint(const std::string& path, const std::string& format, const std::string& config,
                            const torch::nn::Module& net, const torch::optim::Optimizer& optimizer, const std::string& state_json,
                            const std::vector<std::pair<std::string, std::string>>& texts) {
  torch::serialize::OutputArchive a;
  a.write("format", c10::IValue(format));
  a.write("config", c10::IValue(config));
  WriteModule(net, "net.", &a);
  torch::serialize::OutputArchive opt;
  optimizer.save(opt);
  a.write("optimizer", opt);
  a.write("state", c10::IValue(state_json));
  for (const auto& [key, text] : texts) a.write(key, c10::IValue(text));
  SaveArchive(a, path);
}

void LoadTrainingCheckpoint(const std::string& path, const std::string& format, const std::string& what,
                            const std::string& config, torch::nn::Module* net, torch::optim::Optimizer* optimizer,
                            torch::serialize::InputArchive* archive) {
  LoadArchive(path, archive);
  if (ReadArchiveString(*archive, "format", path) != format) throw MakeError(path, ": not ", what);
  const std::string stored = ReadArchiveString(*archive, "config", path);
  if (stored != config)
    throw MakeError(path, ": checkpoint was trained with another network configuration (", stored,
                    "); use another --work-dir or --no-resume");
  ReadModule(*archive, "net.", path, net);
  torch::serialize::InputArchive opt;
  if (!archive->try_read("optimizer", opt)) throw MakeError(path, ": optimizer state missing");
  optimizer->load(opt);
}

}  // namespace glamr::nn
