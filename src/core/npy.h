// numpy .npy and .npz files: read and write, stored and deflated npz, C order.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "src/core/ndarray.h"

namespace glamr {

// Parses one .npy image; `where` names the source in errors. Throws glamr::Error on a
// wrong magic, truncated data, Fortran order or an unsupported dtype.
NdArray ParseNpy(const std::vector<uint8_t>& data, const std::string& where);
std::vector<uint8_t> SerializeNpy(const NdArray& a);

NdArray ReadNpy(const std::string& path);
// Writes atomically (temporary file, then rename).
void WriteNpy(const std::string& path, const NdArray& a);

// Arrays by name; std::map keeps the order of the written archive deterministic.
using NpzMap = std::map<std::string, NdArray>;

struct NpzWriteOptions {
  bool compress = true;  // deflate (np.savez_compressed) or store (np.savez)
};
// Writes atomically; the bytes depend only on the arrays (fixed timestamps).
void WriteNpz(const std::string& path, const NpzMap& arrays, const NpzWriteOptions& options = {});

// Opens an archive and loads members on demand, so that members of dtypes we do not
// support (strings, objects) only fail when asked for.
class NpzReader {
 public:
  explicit NpzReader(const std::string& path);
  ~NpzReader();
  NpzReader(const NpzReader&) = delete;
  NpzReader& operator=(const NpzReader&) = delete;

  const std::string& path() const { return path_; }
  std::vector<std::string> Names() const;  // without the ".npy" suffix
  bool Has(const std::string& name) const;
  NdArray Get(const std::string& name) const;  // throws naming file and member

 private:
  struct Impl;
  std::string path_;
  std::unique_ptr<Impl> impl_;
};

// Loads every member of an archive.
NpzMap ReadNpz(const std::string& path);

}  // namespace glamr
