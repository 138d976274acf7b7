// Helpers of the fuzz targets: a private temporary folder (for the readers that take paths)
// and the one rule of every target: glamr::Error is the expected answer to bad input;
// anything else (another exception, a crash, a sanitizer report) is a finding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

namespace glamr::fuzz {

// A folder of this process, created on first use and removed at exit.
const std::string& TempDir();
// Writes `size` bytes to TempDir()/name and returns the path.
std::string WriteTemp(const std::string& name, const uint8_t* data, size_t size);
// Runs `fn`, swallowing glamr::Error; any other exception aborts with its message.
void Expect(const std::function<void()>& fn);

}  // namespace glamr::fuzz
