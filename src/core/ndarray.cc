#include "src/core/ndarray.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>
#include <sstream>

#include "src/core/error.h"

namespace glamr {

size_t DTypeSize(DType t) {
  switch (t) {
    case DType::kFloat32: return 4;
    case DType::kFloat64: return 8;
    case DType::kInt8: return 1;
    case DType::kInt16: return 2;
    case DType::kInt32: return 4;
    case DType::kInt64: return 8;
    case DType::kUInt8: return 1;
    case DType::kUInt16: return 2;
    case DType::kUInt32: return 4;
    case DType::kUInt64: return 8;
    case DType::kBool: return 1;
    case DType::kUnicode: return 4;
  }
  return 0;
}

size_t NdArray::ItemSize() const {
  return dtype == DType::kUnicode ? 4 * static_cast<size_t>(str_chars) : DTypeSize(dtype);
}

std::string DTypeDescr(DType t) {
  switch (t) {
    case DType::kFloat32: return "<f4";
    case DType::kFloat64: return "<f8";
    case DType::kInt8: return "|i1";
    case DType::kInt16: return "<i2";
    case DType::kInt32: return "<i4";
    case DType::kInt64: return "<i8";
    case DType::kUInt8: return "|u1";
    case DType::kUInt16: return "<u2";
    case DType::kUInt32: return "<u4";
    case DType::kUInt64: return "<u8";
    case DType::kBool: return "|b1";
    case DType::kUnicode: return "<U";
  }
  return "?";
}

std::string DTypeName(DType t) {
  switch (t) {
    case DType::kFloat32: return "float32";
    case DType::kFloat64: return "float64";
    case DType::kInt8: return "int8";
    case DType::kInt16: return "int16";
    case DType::kInt32: return "int32";
    case DType::kInt64: return "int64";
    case DType::kUInt8: return "uint8";
    case DType::kUInt16: return "uint16";
    case DType::kUInt32: return "uint32";
    case DType::kUInt64: return "uint64";
    case DType::kBool: return "bool";
    case DType::kUnicode: return "str";
  }
  return "?";
}

int64_t NdArray::size() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

std::string NdArray::ShapeString() const {
  std::ostringstream os;
  os << "(";
  for (size_t i = 0; i < shape.size(); ++i) os << (i ? ", " : "") << shape[i];
  if (shape.size() == 1) os << ",";
  os << ")";
  return os.str();
}

template <class T> NdArray NdArray::From(std::vector<int64_t> shape, const std::vector<T>& values) {
  NdArray a;
  a.dtype = DTypeOf<T>();
  a.shape = std::move(shape);
  if (a.size() != static_cast<int64_t>(values.size()))
    throw MakeError("NdArray: shape ", a.ShapeString(), " needs ", a.size(), " values, got ", values.size());
  a.bytes.resize(values.size() * sizeof(T));
  if constexpr (std::is_same_v<T, bool>) {
    for (size_t i = 0; i < values.size(); ++i) a.bytes[i] = values[i] ? 1 : 0;
  } else if (!values.empty()) {
    std::memcpy(a.bytes.data(), values.data(), a.bytes.size());
  }
  return a;
}

namespace {
template <class S, class T> void ConvertInto(const uint8_t* src, size_t n, std::vector<T>& out) {
  for (size_t i = 0; i < n; ++i) {
    S v;
    std::memcpy(&v, src + i * sizeof(S), sizeof(S));
    if constexpr (std::is_floating_point_v<S> && std::is_integral_v<T> && !std::is_same_v<T, bool>) {
      // A float outside the integer's range (or NaN) has no conversion in C++ (undefined
      // behaviour): saturate, and let the reader's range check name the value.
      const double hi = std::ldexp(1.0, std::numeric_limits<T>::digits);  // exclusive
      const double lo = std::is_signed_v<T> ? -hi : 0.0;
      const double d = static_cast<double>(v);
      out[i] = d != d ? T(0) : d >= hi ? std::numeric_limits<T>::max() : d < lo ? std::numeric_limits<T>::lowest() : static_cast<T>(v);
    } else {
      out[i] = static_cast<T>(v);
    }
  }
}
}  // namespace

template <class T> std::vector<T> NdArray::As() const {
  const size_t n = static_cast<size_t>(size());
  if (dtype == DType::kUnicode) throw MakeError("NdArray: a string array cannot be read as numbers");
  if (bytes.size() != n * DTypeSize(dtype)) throw MakeError("NdArray: byte count does not match shape ", ShapeString());
  std::vector<T> out(n);
  const uint8_t* p = bytes.data();
  switch (dtype) {
    case DType::kFloat32: ConvertInto<float>(p, n, out); break;
    case DType::kFloat64: ConvertInto<double>(p, n, out); break;
    case DType::kInt8: ConvertInto<int8_t>(p, n, out); break;
    case DType::kInt16: ConvertInto<int16_t>(p, n, out); break;
    case DType::kInt32: ConvertInto<int32_t>(p, n, out); break;
    case DType::kInt64: ConvertInto<int64_t>(p, n, out); break;
    case DType::kUInt8: ConvertInto<uint8_t>(p, n, out); break;
    case DType::kUInt16: ConvertInto<uint16_t>(p, n, out); break;
    case DType::kUInt32: ConvertInto<uint32_t>(p, n, out); break;
    case DType::kUInt64: ConvertInto<uint64_t>(p, n, out); break;
    case DType::kBool:
      for (size_t i = 0; i < n; ++i) out[i] = static_cast<T>(p[i] != 0);
      break;
    case DType::kUnicode: break;
  }
  return out;
}

template <class T> NdArray NdArray::FromMatrix(const Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>& m) {
  std::vector<T> v(static_cast<size_t>(m.size()));
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c) v[static_cast<size_t>(r * m.cols() + c)] = m(r, c);
  return From<T>({m.rows(), m.cols()}, v);
}

Eigen::MatrixXd NdArray::ToMatrixXd() const {
  const std::vector<double> v = As<double>();
  int64_t rows = shape.empty() ? 1 : shape[0];
  int64_t cols = rows == 0 ? 0 : static_cast<int64_t>(v.size()) / std::max<int64_t>(rows, 1);
  if (shape.size() == 1) cols = 1;
  Eigen::MatrixXd m(rows, cols);
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t c = 0; c < cols; ++c) m(r, c) = v[static_cast<size_t>(r * cols + c)];
  return m;
}

std::vector<Eigen::MatrixXd> NdArray::ToMatricesXd() const {
  if (shape.size() < 2) throw MakeError("NdArray::ToMatricesXd: shape ", ShapeString(), " has fewer than 2 dimensions");
  const std::vector<double> v = As<double>();
  const int64_t n = shape[0], rows = shape[1];
  const int64_t cols = n * rows == 0 ? 0 : static_cast<int64_t>(v.size()) / (n * rows);
  std::vector<Eigen::MatrixXd> out(static_cast<size_t>(n), Eigen::MatrixXd(rows, cols));
  for (int64_t i = 0; i < n; ++i)
    for (int64_t r = 0; r < rows; ++r)
      for (int64_t c = 0; c < cols; ++c) out[i](r, c) = v[static_cast<size_t>((i * rows + r) * cols + c)];
  return out;
}

NdArray NdArray::FromString(const std::string& text) {
  std::vector<uint32_t> cps;
  for (size_t i = 0; i < text.size();) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    uint32_t cp = c;
    int extra = 0;
    if (c >= 0xF0) { cp = c & 0x07; extra = 3; }
    else if (c >= 0xE0) { cp = c & 0x0F; extra = 2; }
    else if (c >= 0xC0) { cp = c & 0x1F; extra = 1; }
    ++i;
    for (int k = 0; k < extra && i < text.size(); ++k, ++i) cp = (cp << 6) | (static_cast<unsigned char>(text[i]) & 0x3F);
    cps.push_back(cp);
  }
  NdArray a;
  a.dtype = DType::kUnicode;
  a.str_chars = std::max<int64_t>(1, static_cast<int64_t>(cps.size()));
  a.bytes.assign(static_cast<size_t>(4 * a.str_chars), 0);
  for (size_t i = 0; i < cps.size(); ++i)
    for (int b = 0; b < 4; ++b) a.bytes[4 * i + b] = static_cast<uint8_t>((cps[i] >> (8 * b)) & 0xFF);
  return a;
}

std::string NdArray::AsString() const {
  if (dtype != DType::kUnicode) throw MakeError("NdArray: array of ", DTypeName(dtype), " is not a string");
  std::string out;
  for (size_t i = 0; i + 3 < bytes.size(); i += 4) {
    const uint32_t cp = bytes[i] | (bytes[i + 1] << 8) | (bytes[i + 2] << 16) | (static_cast<uint32_t>(bytes[i + 3]) << 24);
    if (cp == 0) break;
    if (cp < 0x80) out += static_cast<char>(cp);
    else if (cp < 0x800) { out += static_cast<char>(0xC0 | (cp >> 6)); out += static_cast<char>(0x80 | (cp & 0x3F)); }
    else if (cp < 0x10000) { out += static_cast<char>(0xE0 | (cp >> 12)); out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F)); out += static_cast<char>(0x80 | (cp & 0x3F)); }
    else { out += static_cast<char>(0xF0 | (cp >> 18)); out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F)); out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F)); out += static_cast<char>(0x80 | (cp & 0x3F)); }
  }
  return out;
}

#define GLAMR_NDARRAY_T(T)                                                               \
  template NdArray NdArray::From<T>(std::vector<int64_t>, const std::vector<T>&);        \
  template std::vector<T> NdArray::As<T>() const;
GLAMR_NDARRAY_T(float)
GLAMR_NDARRAY_T(double)
GLAMR_NDARRAY_T(int8_t)
GLAMR_NDARRAY_T(int16_t)
GLAMR_NDARRAY_T(int32_t)
GLAMR_NDARRAY_T(int64_t)
GLAMR_NDARRAY_T(uint8_t)
GLAMR_NDARRAY_T(uint16_t)
GLAMR_NDARRAY_T(uint32_t)
GLAMR_NDARRAY_T(uint64_t)
template NdArray NdArray::From<bool>(std::vector<int64_t>, const std::vector<bool>&);
template std::vector<bool> NdArray::As<bool>() const;
template NdArray NdArray::FromMatrix<float>(const Eigen::MatrixXf&);
template NdArray NdArray::FromMatrix<double>(const Eigen::MatrixXd&);

}  // namespace glamr
