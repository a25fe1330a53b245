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
