#include "src/core/rotation.h"

#include <Eigen/Dense>
#include <cmath>

namespace glamr::rot {
namespace {

template <class T> Mat3T<T> Skew(const Vec3T<T>& v) {
  Mat3T<T> K;
  K << T(0), -v.z(), v.y(), v.z(), T(0), -v.x(), -v.y(), v.x(), T(0);
  return K;
}

template <class T> constexpr T SmallAngle() { return std::is_same_v<T, float> ? T(1e-4) : T(1e-8); }

}  // namespace

template <class T> T WrapAngle(T a) {
  const T two_pi = T(2 * M_PI);
  a = std::fmod(a + T(M_PI), two_pi);
  if (a <= T(0)) a += two_pi;
  return a - T(M_PI);
}

template <class T> Mat3T<T> AxisAngleToMatrix(const Vec3T<T>& aa) {
  const T theta = aa.norm();
  const Mat3T<T> K = Skew<T>(aa);
  if (theta < SmallAngle<T>()) return Mat3T<T>::Identity() + K + T(0.5) * K * K;
  const T s = std::sin(theta) / theta;
  const T c = (T(1) - std::cos(theta)) / (theta * theta);
  return Mat3T<T>::Identity() + s * K + c * K * K;
}

template <class T> Vec4T<T> AxisAngleToQuat(const Vec3T<T>& aa) {
  const T theta = aa.norm();
  T k;  // sin(theta / 2) / theta
  if (theta < SmallAngle<T>()) {
    k = T(0.5) - theta * theta / T(48);
  } else {
    k = std::sin(theta / T(2)) / theta;
  }
  return Vec4T<T>(std::cos(theta / T(2)), k * aa.x(), k * aa.y(), k * aa.z());
}

template <class T> Vec4T<T> QuatNormalize(const Vec4T<T>& q) {
  const T n = q.norm();
  if (!(n > T(0))) return Vec4T<T>(T(1), T(0), T(0), T(0));
  return q / n;
}

template <class T> Vec3T<T> QuatToAxisAngle(const Vec4T<T>& q_in) {
  Vec4T<T> q = QuatNormalize(q_in);
  if (q[0] < T(0)) q = -q;  // shorter arc: angle in [0, pi]
  const Vec3T<T> v = q.template tail<3>();
  const T s = v.norm();
  const T angle = T(2) * std::atan2(s, q[0]);
  if (s < SmallAngle<T>()) return v * (T(2) / q[0]);  // angle / s -> 2 / w
  return v * (angle / s);
}

template <class T> Mat3T<T> QuatToMatrix(const Vec4T<T>& q_in) {
  const Vec4T<T> q = QuatNormalize(q_in);
  const T w = q[0], x = q[1], y = q[2], z = q[3];
  Mat3T<T> R;
  R << T(1) - T(2) * (y * y + z * z), T(2) * (x * y - w * z), T(2) * (x * z + w * y),
      T(2) * (x * y + w * z), T(1) - T(2) * (x * x + z * z), T(2) * (y * z - w * x),
      T(2) * (x * z - w * y), T(2) * (y * z + w * x), T(1) - T(2) * (x * x + y * y);
  return R;
}

template <class T> Vec4T<T> MatrixToQuat(const Mat3T<T>& R) {
  // Shepperd: pick the largest of 4w^2, 4x^2, 4y^2, 4z^2 to divide by.
  const T tr = R.trace();
  Vec4T<T> q;
  const T d0 = tr, d1 = R(0, 0), d2 = R(1, 1), d3 = R(2, 2);
  if (d0 >= d1 && d0 >= d2 && d0 >= d3) {
    const T s = std::sqrt(std::max(T(0), T(1) + tr)) * T(2);
    q << s / T(4), (R(2, 1) - R(1, 2)) / s, (R(0, 2) - R(2, 0)) / s, (R(1, 0) - R(0, 1)) / s;
  } else if (d1 >= d2 && d1 >= d3) {
    const T s = std::sqrt(std::max(T(0), T(1) + R(0, 0) - R(1, 1) - R(2, 2))) * T(2);
    q << (R(2, 1) - R(1, 2)) / s, s / T(4), (R(0, 1) + R(1, 0)) / s, (R(0, 2) + R(2, 0)) / s;
  } else if (d2 >= d3) {
    const T s = std::sqrt(std::max(T(0), T(1) + R(1, 1) - R(0, 0) - R(2, 2))) * T(2);
    q << (R(0, 2) - R(2, 0)) / s, (R(0, 1) + R(1, 0)) / s, s / T(4), (R(1, 2) + R(2, 1)) / s;
  } else {
    const T s = std::sqrt(std::max(T(0), T(1) + R(2, 2) - R(0, 0) - R(1, 1))) * T(2);
    q << (R(1, 0) - R(0, 1)) / s, (R(0, 2) + R(2, 0)) / s, (R(1, 2) + R(2, 1)) / s, s / T(4);
  }
  if (q[0] < T(0)) q = -q;
  return QuatNormalize(q);
}

template <class T> Vec3T<T> MatrixToAxisAngle(const Mat3T<T>& R) {
  return QuatToAxisAngle(MatrixToQuat(R));
}

template <class T> Vec6T<T> MatrixTo6D(const Mat3T<T>& R) {
  Vec6T<T> d;
  d << R.col(0), R.col(1);
  return d;
}

template <class T> Mat3T<T> SixDToMatrix(const Vec6T<T>& d6) {
  Vec3T<T> a = d6.template head<3>(), b = d6.template tail<3>();
  Vec3T<T> c0 = a.normalized();
  Vec3T<T> c1 = b - c0.dot(b) * c0;
  if (c1.norm() < T(1e-12)) {  // degenerate: pick any perpendicular
    c1 = c0.unitOrthogonal();
  }
  c1.normalize();
  Mat3T<T> R;
  R.col(0) = c0;
  R.col(1) = c1;
  R.col(2) = c0.cross(c1);
  return R;
}

template <class T> Mat3T<T> ProjectToRotation(const Mat3T<T>& M) {
  Eigen::JacobiSVD<Mat3T<T>> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3T<T> U = svd.matrixU(), V = svd.matrixV();
  if ((U * V.transpose()).determinant() < T(0)) U.col(2) = -U.col(2);
  return U * V.transpose();
}

template <class T> Vec4T<T> QuatMul(const Vec4T<T>& a, const Vec4T<T>& b) {
  return Vec4T<T>(a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
                  a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
                  a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
                  a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]);
}

template <class T> Vec4T<T> QuatConj(const Vec4T<T>& q) { return Vec4T<T>(q[0], -q[1], -q[2], -q[3]); }

template <class T> Vec3T<T> QuatRotate(const Vec4T<T>& q_in, const Vec3T<T>& v) {
  const Vec4T<T> q = QuatNormalize(q_in);
  const Vec3T<T> u = q.template tail<3>();
  const Vec3T<T> t = T(2) * u.cross(v);
  return v + q[0] * t + u.cross(t);
}

template <class T> Vec4T<T> Slerp(const Vec4T<T>& a_in, const Vec4T<T>& b_in, T u) {
  const Vec4T<T> a = QuatNormalize(a_in);
  Vec4T<T> b = QuatNormalize(b_in);
  T d = a.dot(b);
  if (d < T(0)) {
    b = -b;
    d = -d;
  }
  if (d > T(1) - T(1e-6)) return QuatNormalize<T>((T(1) - u) * a + u * b);
  const T theta = std::acos(std::min(d, T(1)));
  const T s = std::sin(theta);
  return QuatNormalize<T>((std::sin((T(1) - u) * theta) / s) * a + (std::sin(u * theta) / s) * b);
}

template <class T> T GeodesicAngle(const Vec4T<T>& a, const Vec4T<T>& b) {
  const Vec4T<T> d = QuatMul(QuatConj(QuatNormalize(a)), QuatNormalize(b));
  return T(2) * std::atan2(d.template tail<3>().norm(), std::abs(d[0]));
}

template <class T> T GeodesicAngle(const Mat3T<T>& A, const Mat3T<T>& B) {
  return MatrixToAxisAngle<T>(A.transpose() * B).norm();
}

template <class T> T HeadingAngle(const Vec4T<T>& q) {
  if (std::abs(q[0]) < T(1e-12) && std::abs(q[3]) < T(1e-12)) return T(0);
  return WrapAngle(T(2) * std::atan2(q[3], q[0]));
}

template <class T> Vec4T<T> HeadingQuat(const Vec4T<T>& q) {
  if (std::abs(q[0]) < T(1e-12) && std::abs(q[3]) < T(1e-12)) return Vec4T<T>(T(1), T(0), T(0), T(0));
  return QuatNormalize(Vec4T<T>(q[0], T(0), T(0), q[3]));
}

template <class T> Vec4T<T> RemoveHeading(const Vec4T<T>& q) {
  return QuatMul(QuatConj(HeadingQuat(q)), QuatNormalize(q));
}

template <class T> Vec4T<T> QuatFromHeading(T phi) {
  return Vec4T<T>(std::cos(phi / T(2)), T(0), T(0), std::sin(phi / T(2)));
}

#define GLAMR_INSTANTIATE_ROT(T)                                           \
  template T WrapAngle<T>(T);                                              \
  template Mat3T<T> AxisAngleToMatrix<T>(const Vec3T<T>&);                 \
  template Vec3T<T> MatrixToAxisAngle<T>(const Mat3T<T>&);                 \
  template Vec4T<T> AxisAngleToQuat<T>(const Vec3T<T>&);                   \
  template Vec3T<T> QuatToAxisAngle<T>(const Vec4T<T>&);                   \
  template Mat3T<T> QuatToMatrix<T>(const Vec4T<T>&);                      \
  template Vec4T<T> MatrixToQuat<T>(const Mat3T<T>&);                      \
  template Vec6T<T> MatrixTo6D<T>(const Mat3T<T>&);                        \
  template Mat3T<T> SixDToMatrix<T>(const Vec6T<T>&);                      \
  template Mat3T<T> ProjectToRotation<T>(const Mat3T<T>&);                 \
  template Vec4T<T> QuatMul<T>(const Vec4T<T>&, const Vec4T<T>&);          \
  template Vec4T<T> QuatConj<T>(const Vec4T<T>&);                          \
  template Vec4T<T> QuatNormalize<T>(const Vec4T<T>&);                     \
  template Vec3T<T> QuatRotate<T>(const Vec4T<T>&, const Vec3T<T>&);       \
  template Vec4T<T> Slerp<T>(const Vec4T<T>&, const Vec4T<T>&, T);         \
  template T GeodesicAngle<T>(const Vec4T<T>&, const Vec4T<T>&);           \
  template T GeodesicAngle<T>(const Mat3T<T>&, const Mat3T<T>&);           \
  template T HeadingAngle<T>(const Vec4T<T>&);                             \
  template Vec4T<T> HeadingQuat<T>(const Vec4T<T>&);                       \
  template Vec4T<T> RemoveHeading<T>(const Vec4T<T>&);                     \
  template Vec4T<T> QuatFromHeading<T>(T);

GLAMR_INSTANTIATE_ROT(float)
GLAMR_INSTANTIATE_ROT(double)

}  // namespace glamr::rot
