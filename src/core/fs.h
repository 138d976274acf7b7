// File helpers: whole-file reads and atomic writes (temporary name, then rename).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace glamr {

std::vector<uint8_t> ReadFileBytes(const std::string& path);
std::string ReadFileText(const std::string& path);
// Reads a file, inflating it when it is gzipped (by magic bytes, not by name).
std::string ReadMaybeGzipped(const std::string& path);

// Writes `bytes` to `path` through `path.tmp-<pid>` and a rename, so that a reader never
// sees a half-written file. Creates missing parent directories.
void AtomicWriteFile(const std::string& path, const void* data, size_t size);
void AtomicWriteFile(const std::string& path, const std::string& text);
// Calls `write(tmp_path)` and renames tmp_path to path when it returns; removes it on throw.
void AtomicWriteWith(const std::string& path, const std::function<void(const std::string& tmp_path)>& write);

}  // namespace glamr
