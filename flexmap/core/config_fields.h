#pragma once
// FLEXMAP_FIELDS(v, a, b, c) inside an option struct's `visit` expands to
//   v("a", a()); v("b", b()); v("c", c());
// so every TORCH_ARG field is named once, and the YAML key always equals the field name.
// (__VA_OPT__ is C++20; GCC >= 8 and Clang accept it in C++17 mode as an extension.)

#define FLEXMAP_CF_PARENS ()
#define FLEXMAP_CF_EXPAND(...) FLEXMAP_CF_EXPAND3(FLEXMAP_CF_EXPAND3(FLEXMAP_CF_EXPAND3(__VA_ARGS__)))
#define FLEXMAP_CF_EXPAND3(...) FLEXMAP_CF_EXPAND2(FLEXMAP_CF_EXPAND2(FLEXMAP_CF_EXPAND2(__VA_ARGS__)))
#define FLEXMAP_CF_EXPAND2(...) FLEXMAP_CF_EXPAND1(FLEXMAP_CF_EXPAND1(FLEXMAP_CF_EXPAND1(__VA_ARGS__)))
#define FLEXMAP_CF_EXPAND1(...) __VA_ARGS__
#define FLEXMAP_CF_ONE(v, name) v(#name, name());
#define FLEXMAP_CF_HELPER(v, first, ...) \
  FLEXMAP_CF_ONE(v, first) __VA_OPT__(FLEXMAP_CF_AGAIN FLEXMAP_CF_PARENS(v, __VA_ARGS__))
#define FLEXMAP_CF_AGAIN() FLEXMAP_CF_HELPER

#define FLEXMAP_FIELDS(v, ...) __VA_OPT__(FLEXMAP_CF_EXPAND(FLEXMAP_CF_HELPER(v, __VA_ARGS__)))

#include <initializer_list>
#include <string>
#include <vector>

#include "flexmap/core/text.h"

namespace flexmap {

// Inside `visit`: an enumerated string option must be one of `choices`; the error lists them.
template <class V>
void check_choice(V& v, const char* key, const std::string& value, std::initializer_list<const char*> choices) {
  bool ok = false;
  for (const char* c : choices) ok = ok || value == c;
  v.check(
      ok, key,
      "must be one of " + join(std::vector<std::string>(choices.begin(), choices.end())) + " (got '" + value + "')");
}

}  // namespace flexmap
