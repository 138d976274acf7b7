#include "src/core/fs.h"

#include <unistd.h>
#include <zlib.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "src/core/error.h"
#include "src/core/validate.h"

namespace glamr {
namespace fs = std::filesystem;

std::vector<uint8_t> ReadFileBytes(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw MakeError(path, ": is a folder, expected a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw MakeError(path, ": cannot open: ", std::strerror(errno));
  in.seekg(0, std::ios::end);
  const std::streamoff n = in.tellg();
  in.seekg(0, std::ios::beg);
  RequireAllocatable(static_cast<double>(n), 1, path + ": file size");
  std::vector<uint8_t> data(static_cast<size_t>(std::max<std::streamoff>(n, 0)));
  if (n > 0 && !in.read(reinterpret_cast<char*>(data.data()), n)) throw MakeError(path, ": read error");
  return data;
}

std::string ReadFileText(const std::string& path) {
  std::vector<uint8_t> b = ReadFileBytes(path);
  return std::string(b.begin(), b.end());
}

std::string ReadMaybeGzipped(const std::string& path) {
  std::vector<uint8_t> raw = ReadFileBytes(path);
  if (raw.size() < 2 || raw[0] != 0x1f || raw[1] != 0x8b) return std::string(raw.begin(), raw.end());
  z_stream zs;
  std::memset(&zs, 0, sizeof(zs));
  if (inflateInit2(&zs, 15 + 32) != Z_OK) throw MakeError(path, ": zlib init failed");
  zs.next_in = raw.data();
  zs.avail_in = static_cast<uInt>(raw.size());
  std::string out;
  std::vector<char> buf(1 << 16);
  int ret = Z_OK;
  while (true) {
    zs.next_out = reinterpret_cast<Bytef*>(buf.data());
    zs.avail_out = static_cast<uInt>(buf.size());
    ret = inflate(&zs, Z_NO_FLUSH);
    out.append(buf.data(), buf.size() - zs.avail_out);
    if (ret == Z_STREAM_END) {
      // Concatenated gzip members: continue with the next one.
      if (zs.avail_in > 0) {
        inflateReset(&zs);
        continue;
      }
      break;
    }
    if (ret != Z_OK) {
      inflateEnd(&zs);
      throw MakeError(path, ": corrupt gzip data (", zs.msg ? zs.msg : "zlib error", ")");
    }
    if (zs.avail_in == 0 && zs.avail_out != 0) {
      inflateEnd(&zs);
      throw MakeError(path, ": truncated gzip file");
    }
  }
  inflateEnd(&zs);
  return out;
}

namespace {
std::string TempNameFor(const std::string& path) {
  return path + ".tmp-" + std::to_string(::getpid());
}
void EnsureParent(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty()) {
    std::error_code ec;
    fs::create_directories(parent, ec);
    if (ec) throw MakeError(parent.string(), ": cannot create directory: ", ec.message());
  }
}
}  // namespace

void AtomicWriteWith(const std::string& path, const std::function<void(const std::string&)>& write) {
  // `--out ""` wrote ".tmp-PID" into the working folder and failed with "cannot rename into
  // place: Success".
  if (path.empty()) throw Error("an empty path (an option or argument given as \"\"): nothing can be written there");
  EnsureParent(path);
  const std::string tmp = TempNameFor(path);
  try {
    write(tmp);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw MakeError(path, ": cannot rename into place: ", ec.message());
  }
}

void AtomicWriteFile(const std::string& path, const void* data, size_t size) {
  AtomicWriteWith(path, [&](const std::string& tmp) {
    FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) throw MakeError(tmp, ": cannot create: ", std::strerror(errno));
    const bool ok = size == 0 || std::fwrite(data, 1, size, f) == size;
    const bool closed = std::fclose(f) == 0;
    if (!ok || !closed) throw MakeError(path, ": write failed: ", std::strerror(errno));
  });
}

void AtomicWriteFile(const std::string& path, const std::string& text) {
  AtomicWriteFile(path, text.data(), text.size());
}

}  // namespace glamr
