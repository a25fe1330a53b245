#pragma once
// Small text helpers for messages and command-line values: the first line of a message, lists
// joined and split.
#include <string>
#include <vector>

namespace flexmap {

// The first line of a message: libtorch errors carry a backtrace after it, and an app or a
// collective's error reports one line.
std::string first_line(const std::string& text);

// "a, b, c" (with the default separator).
std::string join(const std::vector<std::string>& items, const std::string& separator = ", ");

// "a,b,,c" -> {"a", "b", "c"}: the items between separators, empty ones left out.
std::vector<std::string> split_list(const std::string& text, char separator = ',');

}  // namespace flexmap
