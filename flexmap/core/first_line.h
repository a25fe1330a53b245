#pragma once
// The first line of a message: libtorch errors carry a backtrace after it, and an app or a
// collective's error reports one line.
#include <string>

namespace flexmap {

inline std::string first_line(const std::string& text) {
  const auto nl = text.find('\n');
  return nl == std::string::npos ? text : text.substr(0, nl);
}

}  // namespace flexmap
