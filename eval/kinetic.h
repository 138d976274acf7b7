// Kinetic motion features (after fairmotion's KineticFeatures) and the Frechet distance of two
// Gaussians, the parts of FID (eval/fid.h).
#pragma once

#include <Eigen/Core>
#include <vector>

namespace glamr::eval {

struct KineticOptions {
  double fps = 30.0;          // frame time dt = 1 / fps
  int up_axis = 2;            // 2: z-up world (ours); 1: y-up (fairmotion's own data)
  int sliding_window = 2;     // displacements j = -w..w are averaged around each frame
  bool root_relative = true;  // subtract the root joint from every joint of each frame first
  int root_joint = 0;
  // fairmotion computes the backward velocity of its acceleration as (p[k] - p[k-1] / dt),
  // dividing only the second term by dt. false (default): the correct (p[k] - p[k-1]) / dt.
  // true: reproduce the original, for comparison with published numbers.
  bool fairmotion_precedence_slip = false;
};

// Kinetic features of one motion: joints[t] is the (J x 3) matrix of joint positions of frame t
// (metres, world). Returns 3 J numbers, for each joint j in order: the mean over frames
// 1..T-1 of the squared horizontal speed (m^2/s^2), of the squared vertical speed, and the
// mean norm of the acceleration (m/s^2). See docs/metrics.md for the exact windows. Throws
// glamr::Error for fewer than 3 frames or frames of different joint counts.
Eigen::VectorXd KineticFeatures(const std::vector<Eigen::MatrixX3d>& joints, const KineticOptions& options = {});

// The Frechet distance of two Gaussians: ||mu1 - mu2||^2 + Tr(S1 + S2 - 2 sqrt(S1 S2)), the
// principal square root from a complex Schur form; when it is not finite, 1e-5 is added to both
// diagonals and it is retried (NaN when still not finite); the imaginary part of the trace is
// dropped. The FID protocol around it (reference normalisation, small sets) is eval/fid.h.
double FrechetDistance(const Eigen::VectorXd& mu1, const Eigen::MatrixXd& sigma1, const Eigen::VectorXd& mu2,
                       const Eigen::MatrixXd& sigma2);

// Stacks per-motion feature vectors (all of one length) into a (motions x features) matrix.
Eigen::MatrixXd StackFeatures(const std::vector<Eigen::VectorXd>& features);

}  // namespace glamr::eval
