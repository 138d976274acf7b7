// The one exception type of the project: a message that names the file, line or field.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace glamr {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// Builds a message from streamable parts: throw MakeError("file ", path, ": bad magic").
template <class... Parts> Error MakeError(const Parts&... parts) {
  std::ostringstream os;
  (os << ... << parts);
  return Error(os.str());
}

}  // namespace glamr
