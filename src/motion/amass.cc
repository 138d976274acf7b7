#include "src/motion/amass.h"

#include "src/body/default_body.h"
#include "src/core/error.h"
#include "src/core/npy.h"
#include "src/core/validate.h"
#include "src/motion/foot_ground.h"
#include "src/motion/resample.h"

namespace glamr {

MotionClip ReadAmassNpz(const std::string& path, double fps) {
  NpzReader r(path);
  for (const char* f : {"poses", "trans", "mocap_framerate"})
    if (!r.Has(f)) throw MakeError(path, ": AMASS file has no '", f, "' array");
  const NdArray poses = r.Get("poses");
  if (poses.ndim() != 2 || (poses.shape[1] != 156 && poses.shape[1] != 165))
    throw MakeError(path, ": field 'poses' has shape ", poses.ShapeString(), ", expected (T, 156) (SMPL-H) or (T, 165) (SMPL-X)");
  const NdArray trans = r.Get("trans");
  if (trans.ndim() != 2 || trans.shape[1] != 3 || trans.shape[0] != poses.shape[0])
    throw MakeError(path, ": field 'trans' has shape ", trans.ShapeString(), ", expected (", poses.shape[0], ", 3)");
  const std::vector<double> rate = r.Get("mocap_framerate").As<double>();
  if (rate.size() != 1) throw MakeError(path, ": field 'mocap_framerate' must be one positive number");
  RequireInRange(rate[0], 1, 1e5, path + ": field 'mocap_framerate'");
  RequireFiniteArray(poses, path + ": field 'poses'", 1e4);  // axis-angle radians
  RequireFiniteArray(trans, path + ": field 'trans'", kMaxAbsMetres);
  const Eigen::MatrixXd p = poses.ToMatrixXd();
  const int T = static_cast<int>(p.rows());
  if (T == 0) throw MakeError(path, ": field 'poses' has no frames");
  MotionClip c;
  c.source = path;
  c.licence = "AMASS";
  c.skeleton = "smplh";
  c.fps = rate[0];
  c.root_orient = p.leftCols(3);
  c.pose_body = Eigen::MatrixXd::Zero(T, 69);
  c.pose_body.leftCols(63) = p.block(0, 3, T, 63);
  c.trans = trans.ToMatrixXd();
  const BodyModel& body = DefaultBodyModel();
  c.betas = Eigen::VectorXd::Zero(body.num_betas());
  c = ResampleClip(c, fps);
  const FootGround feet(body);
  const double g = RobustGroundLevel(feet.LowestZ(c));
  c.trans.col(2).array() -= g;
  return c;
}

}  // namespace glamr
