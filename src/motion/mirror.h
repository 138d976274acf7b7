// Left-right mirroring of motion, the data augmentation both networks train with: a mirrored
// clip is what the same performer would do with left and right swapped, so it doubles the data
// and removes any left/right (turning) bias of the library.
#pragma once

#include <Eigen/Core>

#include "src/motion/clip.h"

namespace glamr {

// SMPL joint (0..23) on the other side of the body (0, 3, 6, 9, 12, 15 map to themselves).
int MirrorJoint(int joint);

// Left-right mirror of a T x 69 body pose: swap left and right joints and reflect each local
// rotation across the body's sagittal plane x = 0, i.e. (ax, ay, az) -> (ax, -ay, -az).
// Throws when the column count is not 69.
Eigen::MatrixXd MirrorPoseBody(const Eigen::MatrixXd& pose_body);

// The whole clip reflected across the world plane y = 0: translation (x, y, z) -> (x, -y, z),
// root orientation R -> diag(1,-1,1) R diag(-1,1,1) (world reflection on the left, the body's
// sagittal reflection on the right, so the result is a rotation), body pose by MirrorPoseBody.
// Headings negate, so a left turn becomes a right turn. Exact for a body whose rest pelvis lies
// on its sagittal plane (the default body). Name gets the suffix "#mirror".
MotionClip MirrorClip(const MotionClip& clip);

}  // namespace glamr
