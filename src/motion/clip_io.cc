#include "src/motion/clip_io.h"

#include "src/core/error.h"
#include "src/core/npy.h"
#include "src/core/validate.h"

#include <cmath>

namespace glamr {

MotionClip ReadClipNpz(const std::string& path) {
  NpzReader r(path);
  for (const char* f : {"poses", "trans"})
    if (!r.Has(f)) throw MakeError(path, ": motion clip has no '", f, "' array");
  MotionClip c;
  const NdArray poses = r.Get("poses");
  if (poses.ndim() != 2 || poses.shape[1] < 72)
    throw MakeError(path, ": field 'poses' has shape ", poses.ShapeString(), ", expected (T, 72)");
  const NdArray trans = r.Get("trans");
  if (trans.ndim() != 2 || trans.shape[1] != 3 || trans.shape[0] != poses.shape[0])
    throw MakeError(path, ": field 'trans' has shape ", trans.ShapeString(), ", expected (", poses.shape[0], ", 3)");
  RequireFiniteArray(poses, path + ": field 'poses'", 1e4);
  RequireFiniteArray(trans, path + ": field 'trans'", kMaxAbsMetres);
  const Eigen::MatrixXd p = poses.ToMatrixXd();
  c.root_orient = p.leftCols(3);
  c.pose_body = p.block(0, 3, p.rows(), 69);
  c.trans = trans.ToMatrixXd();
  if (r.Has("betas")) {
    const NdArray ba = r.Get("betas");
    RequireFiniteArray(ba, path + ": field 'betas'", 1e3);
    const std::vector<double> b = ba.As<double>();
    c.betas = Eigen::Map<const Eigen::VectorXd>(b.data(), static_cast<Eigen::Index>(b.size()));
  } else {
    c.betas = Eigen::VectorXd::Zero(10);
  }
  if (r.Has("mocap_framerate")) {
    const std::vector<double> f = r.Get("mocap_framerate").As<double>();
    if (f.size() != 1) throw MakeError(path, ": field 'mocap_framerate' must be one positive number");
    RequireInRange(f[0], 1e-3, 1e5, path + ": field 'mocap_framerate'");
    c.fps = f[0];
  }
  auto str = [&](const char* k) { return r.Has(k) ? r.Get(k).AsString() : std::string(); };
  c.name = str("name");
  c.source = str("source");
  c.licence = str("licence");
  c.skeleton = str("skeleton");
  return c;
}

void WriteClipNpz(const MotionClip& c, const std::string& path) {
  const int T = c.num_frames();
  if (c.root_orient.rows() != T || c.pose_body.rows() != T || c.root_orient.cols() != 3 || c.pose_body.cols() != 69)
    throw MakeError(path, ": clip '", c.name, "' has inconsistent arrays (trans ", T, " rows, root_orient ",
                    c.root_orient.rows(), "x", c.root_orient.cols(), ", pose_body ", c.pose_body.rows(), "x", c.pose_body.cols(), ")");
  // Never write a clip of NaN: whatever produced it, the error is here, not in a later reader.
  RequireAllFinite(c.trans, path + ": clip '" + c.name + "' field 'trans'");
  RequireAllFinite(c.root_orient, path + ": clip '" + c.name + "' field 'root_orient'");
  RequireAllFinite(c.pose_body, path + ": clip '" + c.name + "' field 'pose_body'");
  RequireAllFinite(c.betas, path + ": clip '" + c.name + "' field 'betas'");
  if (!std::isfinite(c.fps) || !(c.fps > 0)) throw MakeError(path, ": clip '", c.name, "' has frame rate ", ShortNumber(c.fps));
  Eigen::MatrixXd poses(T, 72);
  poses << c.root_orient, c.pose_body;
  NpzMap a;
  a["poses"] = NdArray::FromMatrix<double>(poses);
  a["trans"] = NdArray::FromMatrix<double>(c.trans);
  a["betas"] = NdArray::From<double>({c.betas.size()}, std::vector<double>(c.betas.data(), c.betas.data() + c.betas.size()));
  a["mocap_framerate"] = NdArray::From<double>({}, {c.fps});
  a["name"] = NdArray::FromString(c.name);
  a["source"] = NdArray::FromString(c.source);
  a["licence"] = NdArray::FromString(c.licence);
  a["skeleton"] = NdArray::FromString(c.skeleton);
  WriteNpz(path, a);
}

}  // namespace glamr
