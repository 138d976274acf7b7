// Occlusion queries by ray casting (Embree 3): is the segment from a camera centre to a point
// blocked by any mesh other than the point's own?
#pragma once

#include <Eigen/Core>
#include <memory>

#include "src/body/body_model.h"

namespace glamr::synth {

class OcclusionTester {
 public:
  OcclusionTester();
  ~OcclusionTester();
  OcclusionTester(const OcclusionTester&) = delete;
  OcclusionTester& operator=(const OcclusionTester&) = delete;

  // Adds or replaces mesh `id` (a person index or an occluder id); a mesh keeps its faces and
  // only its vertices may change between frames.
  void SetMesh(int id, const RowMatX3d& vertices_world, const RowMatX3i& faces);
  // Rebuilds the acceleration structure after SetMesh calls.
  void Commit();
  // True when something other than mesh `ignore_id` lies strictly between `from` and `to`
  // (self-occlusion is not occlusion).
  bool Occluded(const Eigen::Vector3d& from, const Eigen::Vector3d& to, int ignore_id) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace glamr::synth
