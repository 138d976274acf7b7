// Kinetic motion features (after fairmotion's KineticFeatures) and the Frechet distance (FID)
// between two feature sets.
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

// Frechet distance between the Gaussians fitted to two feature sets (rows = motions,
// columns = features). Both sets are first normalised with the ground truth's per-column mean
// and standard deviation (population std; a column with zero std is only centred, and the std
// of the others is floored at 1e-3 of their median, so that a column that barely varies in the
// ground truth cannot dominate). Then
// FID = ||mu_p - mu_g||^2 + Tr(S_p + S_g - 2 sqrt(S_p S_g)) with sample covariances (n - 1);
// when the matrix square root is not finite, 1e-5 is added to both diagonals and it is
// retried (NaN when still not finite); the imaginary part of the trace is dropped. Throws glamr::Error when the column
// counts differ or either set has fewer than 2 rows.
double Fid(const Eigen::MatrixXd& pred_features, const Eigen::MatrixXd& gt_features);

// The Frechet distance of two Gaussians given directly (no normalisation), as used by Fid.
double FrechetDistance(const Eigen::VectorXd& mu1, const Eigen::MatrixXd& sigma1, const Eigen::VectorXd& mu2,
                       const Eigen::MatrixXd& sigma2);

// Stacks per-motion feature vectors (all of one length) into a (motions x features) matrix.
Eigen::MatrixXd StackFeatures(const std::vector<Eigen::VectorXd>& features);

}  // namespace glamr::eval
