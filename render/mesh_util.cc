// Mesh helpers of renderer.h: normals, person colours, boxes.
#include <cmath>

#include "render/renderer.h"

namespace glamr::render {

RowMatX3d VertexNormals(const RowMatX3d& vertices, const RowMatX3i& faces) {
  RowMatX3d n = RowMatX3d::Zero(vertices.rows(), 3);
  for (Eigen::Index t = 0; t < faces.rows(); ++t) {
    const int a = faces(t, 0), b = faces(t, 1), c = faces(t, 2);
    // The cross product's length is twice the area: area weighting for free.
    const Eigen::RowVector3d fn = (vertices.row(b) - vertices.row(a)).cross(vertices.row(c) - vertices.row(a));
    n.row(a) += fn;
    n.row(b) += fn;
    n.row(c) += fn;
  }
  for (Eigen::Index i = 0; i < n.rows(); ++i) {
    const double len = n.row(i).norm();
    if (len > 0) n.row(i) /= len;
  }
  return n;
}

Eigen::Vector3d PersonColor(int index) {
  static const double kPalette[10][3] = {
      {0.90, 0.45, 0.30}, {0.30, 0.55, 0.90}, {0.40, 0.80, 0.45}, {0.95, 0.78, 0.30}, {0.70, 0.45, 0.85},
      {0.30, 0.80, 0.80}, {0.90, 0.50, 0.65}, {0.60, 0.70, 0.30}, {0.55, 0.55, 0.60}, {0.85, 0.60, 0.40}};
  const int i = ((index % 10) + 10) % 10;
  return {kPalette[i][0], kPalette[i][1], kPalette[i][2]};
}

Mesh BoxMesh(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  // Four vertices per side so that normals stay flat.
  Mesh m;
  m.vertices_world.resize(24, 3);
  m.faces.resize(12, 3);
  int v = 0, f = 0;
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int u = (axis + 1) % 3, w = (axis + 2) % 3;
      const double c = side ? hi[axis] : lo[axis];
      const double us[4] = {lo[u], hi[u], hi[u], lo[u]}, ws[4] = {lo[w], lo[w], hi[w], hi[w]};
      for (int k = 0; k < 4; ++k) {
        Eigen::Vector3d p;
        p[axis] = c;
        p[u] = us[k];
        p[w] = ws[k];
        m.vertices_world.row(v + k) = p.transpose();
      }
      // (u, w, axis) is right-handed, so (0, 1, 2) winds counter-clockwise seen from +axis.
      if (side) {
        m.faces.row(f++) << v, v + 1, v + 2;
        m.faces.row(f++) << v, v + 2, v + 3;
      } else {
        m.faces.row(f++) << v, v + 2, v + 1;
        m.faces.row(f++) << v, v + 3, v + 2;
      }
      v += 4;
    }
  return m;
}

}  // namespace glamr::render
