// A typed n-dimensional array in C order: what .npy files hold.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace glamr {

// kUnicode is numpy's fixed-width UTF-32 string ('<U<n>'), used for metadata such as a clip's
// source and licence.
enum class DType { kFloat32, kFloat64, kInt8, kInt16, kInt32, kInt64, kUInt8, kUInt16, kUInt32, kUInt64, kBool, kUnicode };

// Bytes per element (per character for kUnicode) and the numpy descriptor ("<f4", "|b1", ...).
size_t DTypeSize(DType t);
std::string DTypeDescr(DType t);
std::string DTypeName(DType t);

template <class T> constexpr DType DTypeOf();
template <> constexpr DType DTypeOf<float>() { return DType::kFloat32; }
template <> constexpr DType DTypeOf<double>() { return DType::kFloat64; }
template <> constexpr DType DTypeOf<int8_t>() { return DType::kInt8; }
template <> constexpr DType DTypeOf<int16_t>() { return DType::kInt16; }
template <> constexpr DType DTypeOf<int32_t>() { return DType::kInt32; }
template <> constexpr DType DTypeOf<int64_t>() { return DType::kInt64; }
template <> constexpr DType DTypeOf<uint8_t>() { return DType::kUInt8; }
template <> constexpr DType DTypeOf<uint16_t>() { return DType::kUInt16; }
template <> constexpr DType DTypeOf<uint32_t>() { return DType::kUInt32; }
template <> constexpr DType DTypeOf<uint64_t>() { return DType::kUInt64; }
template <> constexpr DType DTypeOf<bool>() { return DType::kBool; }

struct NdArray {
  DType dtype = DType::kFloat64;
  std::vector<int64_t> shape;
  std::vector<uint8_t> bytes;  // little-endian, C order
  int64_t str_chars = 0;       // characters per element, kUnicode only

  size_t ItemSize() const;  // bytes per element

  int64_t size() const;  // number of elements
  int ndim() const { return static_cast<int>(shape.size()); }
  std::string ShapeString() const;  // "(24, 3)"

  // Builds an array from values of a supported type; throws if sizes disagree.
  template <class T> static NdArray From(std::vector<int64_t> shape, const std::vector<T>& values);
  // Every element converted to T (any numeric dtype; bool gives 0/1).
  template <class T> std::vector<T> As() const;

  // Row-major 2-D views: an (R, C) array from an Eigen matrix and back. A 1-D array reads as
  // a column; higher-dimensional arrays read with their leading dimension as rows.
  template <class T = double> static NdArray FromMatrix(const Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>& m);
  Eigen::MatrixXd ToMatrixXd() const;
  // An (N, R, ...) array as N matrices of R rows, the remaining dimensions flattened into the
  // columns (e.g. per-person (T x C) matrices of a (P, T, C) array). Throws below 2 dimensions.
  std::vector<Eigen::MatrixXd> ToMatricesXd() const;

  // A 0-d unicode array holding `text` (UTF-8 in, UTF-32 stored), and back.
  static NdArray FromString(const std::string& text);
  std::string AsString() const;  // throws unless dtype is kUnicode
};

}  // namespace glamr
