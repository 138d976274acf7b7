#include "src/core/npy.h"

#include <zip.h>

#include <climits>
#include <cstdint>
#include <cstring>
#include <sstream>

#include "src/core/error.h"
#include "src/core/fs.h"
#include "src/core/validate.h"

namespace glamr {
namespace {

const char kMagic[] = "\x93NUMPY";

bool ParseDescr(const std::string& d, DType* out) {
  if (d.size() < 3) return false;
  const char order = d[0];
  const std::string code = d.substr(1);
  if (order == '>') return false;  // big-endian
  if (order != '<' && order != '|' && order != '=') return false;
  if (code.size() >= 2 && code[0] == 'U') {  // fixed-width unicode, characters after 'U'
    *out = DType::kUnicode;
    return true;
  }
  static const std::pair<const char*, DType> kCodes[] = {
      {"f4", DType::kFloat32}, {"f8", DType::kFloat64}, {"i1", DType::kInt8},   {"i2", DType::kInt16},
      {"i4", DType::kInt32},   {"i8", DType::kInt64},   {"u1", DType::kUInt8},  {"u2", DType::kUInt16},
      {"u4", DType::kUInt32},  {"u8", DType::kUInt64},  {"b1", DType::kBool}};
  for (const auto& [c, t] : kCodes) {
    if (code == c) {
      *out = t;
      return true;
    }
  }
  return false;
}

// Value of `key` in the header dict text, up to the next top-level comma or brace.
std::string HeaderValue(const std::string& header, const std::string& key, const std::string& where) {
  const std::string quoted = "'" + key + "'";
  size_t p = header.find(quoted);
  if (p == std::string::npos) throw MakeError(where, ": npy header has no '", key, "' field");
  p = header.find(':', p + quoted.size());
  if (p == std::string::npos) throw MakeError(where, ": npy header field '", key, "' has no value");
  ++p;
  while (p < header.size() && header[p] == ' ') ++p;
  if (p < header.size() && header[p] == '(') {
    size_t e = header.find(')', p);
    if (e == std::string::npos) throw MakeError(where, ": npy header shape is not closed");
    return header.substr(p, e - p + 1);
  }
  size_t e = p;
  while (e < header.size() && header[e] != ',' && header[e] != '}') ++e;
  std::string v = header.substr(p, e - p);
  while (!v.empty() && v.back() == ' ') v.pop_back();
  if (v.size() >= 2 && (v.front() == '\'' || v.front() == '"')) v = v.substr(1, v.size() - 2);
  return v;
}

std::vector<int64_t> ParseShape(const std::string& s, const std::string& where) {
  std::vector<int64_t> shape;
  std::string inner = s.substr(1, s.size() - 2);
  std::stringstream ss(inner);
  std::string tok;
  while (std::getline(ss, tok, ',')) {
    size_t a = tok.find_first_not_of(" ");
    if (a == std::string::npos) continue;
    tok = tok.substr(a);
    while (!tok.empty() && (tok.back() == ' ' || tok.back() == 'L')) tok.pop_back();
    char* end = nullptr;
    long long v = std::strtoll(tok.c_str(), &end, 10);
    if (end == tok.c_str() || *end != '\0' || v < 0 || v == LLONG_MAX) throw MakeError(where, ": bad npy shape ", s);
    shape.push_back(v);
  }
  return shape;
}

}  // namespace

NdArray ParseNpy(const std::vector<uint8_t>& data, const std::string& where) {
  if (data.size() < 10 || std::memcmp(data.data(), kMagic, 6) != 0)
    throw MakeError(where, ": not a .npy file (wrong magic)");
  const int major = data[6];
  size_t header_len = 0, offset = 0;
  if (major == 1) {
    header_len = data[8] | (size_t(data[9]) << 8);
    offset = 10;
  } else if (major == 2 || major == 3) {
    if (data.size() < 12) throw MakeError(where, ": truncated .npy header");
    header_len = data[8] | (size_t(data[9]) << 8) | (size_t(data[10]) << 16) | (size_t(data[11]) << 24);
    offset = 12;
  } else {
    throw MakeError(where, ": unsupported .npy format version ", major);
  }
  if (offset + header_len > data.size()) throw MakeError(where, ": truncated .npy header");
  const std::string header(reinterpret_cast<const char*>(data.data() + offset), header_len);
  NdArray a;
  const std::string descr = HeaderValue(header, "descr", where);
  if (!ParseDescr(descr, &a.dtype))
    throw MakeError(where, ": unsupported dtype '", descr,
                    "' (supported: float32/64, int8/16/32/64, uint8/16/32/64, bool, unicode, little-endian)");
  if (a.dtype == DType::kUnicode) {
    a.str_chars = std::strtoll(descr.c_str() + 2, nullptr, 10);
    if (a.str_chars <= 0 || a.str_chars > (int64_t(1) << 24)) throw MakeError(where, ": bad unicode dtype '", descr, "'");
  }
  const std::string fortran = HeaderValue(header, "fortran_order", where);
  if (fortran == "True") throw MakeError(where, ": Fortran-order arrays are not supported (save with np.ascontiguousarray)");
  if (fortran != "False") throw MakeError(where, ": bad fortran_order value '", fortran, "'");
  const std::string shape = HeaderValue(header, "shape", where);
  if (shape.empty() || shape.front() != '(') throw MakeError(where, ": bad npy shape '", shape, "'");
  a.shape = ParseShape(shape, where);
  const size_t have = data.size() - offset - header_len;
  // The element count, overflow-safe: a header may claim any shape.
  size_t need = a.ItemSize();
  for (int64_t d : a.shape) {
    if (d != 0 && need > have / static_cast<size_t>(d)) {
      need = SIZE_MAX;
      break;
    }
    need *= static_cast<size_t>(d);
  }
  for (int64_t d : a.shape)
    if (d == 0) need = 0;
  if (need == SIZE_MAX)
    throw MakeError(where, ": truncated .npy data: shape ", a.ShapeString(), " of ", DTypeName(a.dtype),
                    " needs more bytes than the file's ", have);
  if (have < need)
    throw MakeError(where, ": truncated .npy data: shape ", a.ShapeString(), " of ", DTypeName(a.dtype), " needs ", need,
                    " bytes, file has ", have);
  a.bytes.assign(data.begin() + static_cast<std::ptrdiff_t>(offset + header_len),
                 data.begin() + static_cast<std::ptrdiff_t>(offset + header_len + need));
  return a;
}

std::vector<uint8_t> SerializeNpy(const NdArray& a) {
  if (a.bytes.size() != static_cast<size_t>(a.size()) * a.ItemSize())
    throw MakeError("SerializeNpy: byte count does not match shape ", a.ShapeString());
  std::string descr = DTypeDescr(a.dtype);
  if (a.dtype == DType::kUnicode) descr += std::to_string(a.str_chars);
  std::string header = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': " + a.ShapeString() + ", }";
  const size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header.push_back('\n');
  std::vector<uint8_t> out(10 + header.size() + a.bytes.size());
  std::memcpy(out.data(), kMagic, 6);
  out[6] = 1;
  out[7] = 0;
  out[8] = static_cast<uint8_t>(header.size() & 0xff);
  out[9] = static_cast<uint8_t>(header.size() >> 8);
  std::memcpy(out.data() + 10, header.data(), header.size());
  if (!a.bytes.empty()) std::memcpy(out.data() + 10 + header.size(), a.bytes.data(), a.bytes.size());
  return out;
}

NdArray ReadNpy(const std::string& path) { return ParseNpy(ReadFileBytes(path), path); }

void WriteNpy(const std::string& path, const NdArray& a) {
  const std::vector<uint8_t> bytes = SerializeNpy(a);
  AtomicWriteFile(path, bytes.data(), bytes.size());
}

namespace {
std::string ZipErrorString(int code) {
  zip_error_t e;
  zip_error_init_with_code(&e, code);
  std::string s = zip_error_strerror(&e);
  zip_error_fini(&e);
  return s;
}
}  // namespace

void WriteNpz(const std::string& path, const NpzMap& arrays, const NpzWriteOptions& options) {
  AtomicWriteWith(path, [&](const std::string& tmp) {
    int err = 0;
    zip_t* za = zip_open(tmp.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &err);
    if (!za) throw MakeError(path, ": cannot create archive: ", ZipErrorString(err));
    std::vector<std::vector<uint8_t>> buffers;  // must outlive zip_close
    buffers.reserve(arrays.size());
    try {
      for (const auto& [name, arr] : arrays) {
        buffers.push_back(SerializeNpy(arr));
        const auto& b = buffers.back();
        zip_source_t* src = zip_source_buffer(za, b.data(), b.size(), 0);
        if (!src) throw MakeError(path, ": ", zip_strerror(za));
        const zip_int64_t idx = zip_file_add(za, (name + ".npy").c_str(), src, ZIP_FL_OVERWRITE | ZIP_FL_ENC_UTF_8);
        if (idx < 0) {
          zip_source_free(src);
          throw MakeError(path, ": cannot add '", name, "': ", zip_strerror(za));
        }
        zip_set_file_compression(za, static_cast<zip_uint64_t>(idx), options.compress ? ZIP_CM_DEFLATE : ZIP_CM_STORE, 6);
        // 1980-01-01 00:00: fixed so that the same arrays give the same bytes.
        zip_file_set_dostime(za, static_cast<zip_uint64_t>(idx), 0, (0 << 9) | (1 << 5) | 1, 0);
      }
    } catch (...) {
      zip_discard(za);
      throw;
    }
    if (zip_close(za) != 0) {
      std::string msg = zip_strerror(za);
      zip_discard(za);
      throw MakeError(path, ": cannot write archive: ", msg);
    }
  });
}

struct NpzReader::Impl {
  zip_t* za = nullptr;
  std::vector<std::string> names;  // member names as stored
};

NpzReader::NpzReader(const std::string& path) : path_(path), impl_(std::make_unique<Impl>()) {
  int err = 0;
  impl_->za = zip_open(path.c_str(), ZIP_RDONLY | ZIP_CHECKCONS, &err);
  if (!impl_->za) {
    if (err == ZIP_ER_NOENT || err == ZIP_ER_OPEN) throw MakeError(path, ": cannot open: ", ZipErrorString(err));
    throw MakeError(path, ": not a valid .npz archive (", ZipErrorString(err), ")");
  }
  const zip_int64_t n = zip_get_num_entries(impl_->za, 0);
  for (zip_int64_t i = 0; i < n; ++i) {
    const char* nm = zip_get_name(impl_->za, static_cast<zip_uint64_t>(i), 0);
    if (nm) impl_->names.emplace_back(nm);
  }
}

NpzReader::~NpzReader() {
  if (impl_ && impl_->za) zip_discard(impl_->za);
}

std::vector<std::string> NpzReader::Names() const {
  std::vector<std::string> out;
  for (const std::string& n : impl_->names) {
    if (n.size() > 4 && n.compare(n.size() - 4, 4, ".npy") == 0) out.push_back(n.substr(0, n.size() - 4));
  }
  return out;
}

bool NpzReader::Has(const std::string& name) const {
  for (const std::string& n : impl_->names)
    if (n == name + ".npy") return true;
  return false;
}

NdArray NpzReader::Get(const std::string& name) const {
  const std::string member = name + ".npy";
  const std::string where = path_ + ": member '" + name + "'";
  zip_stat_t st;
  zip_stat_init(&st);
  if (zip_stat(impl_->za, member.c_str(), 0, &st) != 0) throw MakeError(path_, ": has no array '", name, "'");
  zip_file_t* zf = zip_fopen(impl_->za, member.c_str(), 0);
  if (!zf) throw MakeError(where, ": cannot open: ", zip_strerror(impl_->za));
  try {
    // The sizes come from the archive's headers: deflate expands at most ~1032:1, and a stored
    // member is as large as its data, so a larger claim is a corrupt (or hostile) archive.
    if ((st.valid & ZIP_STAT_COMP_SIZE) && (st.valid & ZIP_STAT_SIZE) &&
        static_cast<double>(st.size) > 1100.0 * static_cast<double>(st.comp_size) + 4096)
      throw MakeError(where, ": corrupt archive: ", st.size, " bytes claimed from ", st.comp_size, " compressed");
    RequireAllocatable(static_cast<double>(st.size), 1, where + ": uncompressed size");
  } catch (...) {
    zip_fclose(zf);
    throw;
  }
  std::vector<uint8_t> data(static_cast<size_t>(st.size));
  zip_int64_t got = data.empty() ? 0 : zip_fread(zf, data.data(), data.size());
  zip_fclose(zf);
  if (got < 0 || static_cast<zip_uint64_t>(got) != st.size) throw MakeError(where, ": truncated or corrupt data");
  return ParseNpy(data, where);
}

NpzMap ReadNpz(const std::string& path) {
  NpzReader r(path);
  NpzMap out;
  for (const std::string& n : r.Names()) out[n] = r.Get(n);
  return out;
}

}  // namespace glamr
