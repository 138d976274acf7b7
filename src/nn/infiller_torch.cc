// The LibTorch side of Infiller: random initialisation, Save, conversions between the torch
// network and the torch-free one, and the torch network as an InfillerBackend.
#include "src/nn/infiller.h"
#include "src/nn/infiller_net.h"
#include "src/nn/nn_common_torch.h"

namespace glamr::nn {

InfillerNet NewInfillerNet(const InfillerConfig& config, uint64_t seed) {
  CheckInfillerConfig(config);
  torch::manual_seed(seed);
  InfillerNet net(config);
  net->eval();
  return net;
}

Infiller FromTorchNet(const InfillerNetImpl& net, const std::string& metadata) {
  return Infiller(std::make_unique<Infiller::Impl>(net.config(), ModuleTensors(net), metadata, "infiller network"));
}

InfillerNet ToTorchNet(const Infiller& infiller) {
  InfillerNet net(infiller.config());
  CopyIntoModule(infiller.impl().tensors, "infiller", net.get());
  net->eval();
  return net;
}

Infiller::Infiller(const InfillerConfig& config, uint64_t seed) : Infiller(FromTorchNet(*NewInfillerNet(config, seed), "")) {}

void Infiller::Save(const std::string& path, const std::string& metadata) const {
  SaveWeightsFile(*ToTorchNet(*this), kInfillerFormat, InfillerConfigToJson(impl_->config), metadata, path);
  impl_->metadata = metadata;
}

namespace {

// N * L rows <-> (L, N, E) sequence-first tensors.
torch::Tensor ToSeqFirst(const MatF& m, int N) {
  const int64_t L = m.rows() / N;
  return torch::from_blob(const_cast<float*>(m.data()), {N, L, m.cols()}, torch::kFloat32).transpose(0, 1).clone();
}
MatF FromSeqFirst(const torch::Tensor& t) {
  const torch::Tensor c = t.detach().transpose(0, 1).contiguous();  // (N, L, E)
  return Eigen::Map<const MatF>(c.data_ptr<float>(), c.size(0) * c.size(1), c.size(2));
}
torch::Tensor Flags(const std::vector<char>& f, int N) {
  torch::Tensor t = torch::zeros({N, static_cast<int64_t>(f.size()) / N}, torch::kBool);
  bool* p = t.data_ptr<bool>();
  for (size_t i = 0; i < f.size(); ++i) p[i] = f[i] != 0;
  return t;
}
MatF FromRows(const torch::Tensor& t) {
  const torch::Tensor c = t.detach().contiguous();
  return Eigen::Map<const MatF>(c.data_ptr<float>(), c.size(0), c.size(1));
}

}  // namespace

InfillerMemory TorchInfillerBackend::EncodeContext(const MatF& pose6d, const std::vector<char>& visible, int N) const {
  torch::NoGradGuard no_grad;
  auto [memory, mask] = net_.EncodeContext(ToSeqFirst(pose6d, N), Flags(visible, N));
  InfillerMemory m;
  m.n = N;
  m.memory = FromSeqFirst(memory);
  const torch::Tensor mk = mask.contiguous();
  m.ignored.assign(mk.data_ptr<bool>(), mk.data_ptr<bool>() + mk.numel());
  return m;
}

void TorchInfillerBackend::Prior(const InfillerMemory& m, MatF* mu, MatF* logvar) const {
  torch::NoGradGuard no_grad;
  const GaussianParams p = net_.PriorModes(ToSeqFirst(m.memory, m.n), Flags(m.ignored, m.n));
  // (M, N, latent) -> rows n * M + mode.
  *mu = FromRows(p.mu.transpose(0, 1).reshape({-1, p.mu.size(2)}).contiguous());
  *logvar = FromRows(p.logvar.transpose(0, 1).reshape({-1, p.logvar.size(2)}).contiguous());
}

MatF TorchInfillerBackend::Decode(const MatF& z, const InfillerMemory& m) const {
  torch::NoGradGuard no_grad;
  const torch::Tensor zt = torch::from_blob(const_cast<float*>(z.data()), {z.rows(), z.cols()}, torch::kFloat32).clone();
  return FromSeqFirst(net_.Decode(zt, ToSeqFirst(m.memory, m.n), Flags(m.ignored, m.n)));
}

}  // namespace glamr::nn
