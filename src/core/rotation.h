// Rotations in every representation the pipeline uses, in float and double.
//
// Conventions: quaternions are stored as Vec4 (w, x, y, z); axis-angle is a Vec3 whose
// direction is the axis and norm the angle in radians; 6D is the first two columns of the
// rotation matrix stacked (c0, c1). "Heading" is the twist about world +z.
#pragma once

#include <Eigen/Core>

namespace glamr {

template <class T> using Vec3T = Eigen::Matrix<T, 3, 1>;
template <class T> using Vec4T = Eigen::Matrix<T, 4, 1>;
template <class T> using Vec6T = Eigen::Matrix<T, 6, 1>;
template <class T> using Mat3T = Eigen::Matrix<T, 3, 3>;
using Vec3 = Vec3T<double>;
using Vec4 = Vec4T<double>;
using Vec6 = Vec6T<double>;
using Mat3 = Mat3T<double>;
using Quat = Vec4;  // (w, x, y, z)

namespace rot {

// Rotation matrix of an axis-angle vector (Rodrigues); exact near angle 0.
template <class T> Mat3T<T> AxisAngleToMatrix(const Vec3T<T>& aa);
// Axis-angle with angle in [0, pi]; robust near 0 and near pi (through MatrixToQuat).
template <class T> Vec3T<T> MatrixToAxisAngle(const Mat3T<T>& R);
// Unit quaternion (w >= 0 not enforced) of an axis-angle vector.
template <class T> Vec4T<T> AxisAngleToQuat(const Vec3T<T>& aa);
// Axis-angle with angle in [0, pi] of a quaternion; the input is normalised first.
template <class T> Vec3T<T> QuatToAxisAngle(const Vec4T<T>& q);
// Rotation matrix of a quaternion; the input is normalised first.
template <class T> Mat3T<T> QuatToMatrix(const Vec4T<T>& q);
// Unit quaternion with w >= 0 of a rotation matrix (Shepperd's method). A nearly orthonormal
// input gives the quaternion of its nearest rotation to first order; use ProjectToRotation
// first for a matrix far from orthonormal.
template <class T> Vec4T<T> MatrixToQuat(const Mat3T<T>& R);
// First two columns of R.
template <class T> Vec6T<T> MatrixTo6D(const Mat3T<T>& R);
// Rotation from a 6D vector by Gram-Schmidt of its two columns (any non-degenerate input).
template <class T> Mat3T<T> SixDToMatrix(const Vec6T<T>& d6);
// Nearest rotation matrix (polar decomposition through SVD, det +1).
template <class T> Mat3T<T> ProjectToRotation(const Mat3T<T>& M);

// Quaternion algebra on (w, x, y, z).
template <class T> Vec4T<T> QuatMul(const Vec4T<T>& a, const Vec4T<T>& b);
template <class T> Vec4T<T> QuatConj(const Vec4T<T>& q);
template <class T> Vec4T<T> QuatNormalize(const Vec4T<T>& q);
template <class T> Vec3T<T> QuatRotate(const Vec4T<T>& q, const Vec3T<T>& v);
// Spherical interpolation along the shorter arc; u in [0, 1].
template <class T> Vec4T<T> Slerp(const Vec4T<T>& a, const Vec4T<T>& b, T u);

// Geodesic angle in [0, pi] between two rotations.
template <class T> T GeodesicAngle(const Mat3T<T>& A, const Mat3T<T>& B);
template <class T> T GeodesicAngle(const Vec4T<T>& a, const Vec4T<T>& b);

// Heading: the twist about world z of q = q_heading * q_rest, phi = 2 atan2(q_z, q_w),
// wrapped to (-pi, pi]. Defined as 0 when the twist is undefined (q_w = q_z = 0).
template <class T> T HeadingAngle(const Vec4T<T>& q);
// The heading rotation normalize(w, 0, 0, z) (identity when undefined).
template <class T> Vec4T<T> HeadingQuat(const Vec4T<T>& q);
// q with its heading removed: conj(HeadingQuat(q)) * q.
template <class T> Vec4T<T> RemoveHeading(const Vec4T<T>& q);
// Quaternion of a rotation by phi about world z.
template <class T> Vec4T<T> QuatFromHeading(T phi);

// Wraps an angle to (-pi, pi].
template <class T> T WrapAngle(T a);

}  // namespace rot
}  // namespace glamr
