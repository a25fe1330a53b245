#include "flexmap/io/json/json_number.h"

#include <charconv>
#include <clocale>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>

#include <locale.h>
#include <stdlib.h>

namespace flexmap::io::json {

namespace {

inline bool is_digit(char c) { return static_cast<unsigned char>(c - '0') < 10; }

// The grammar and the decimal parts of one literal.
struct Parts {
  bool negative = false;
  uint64_t mantissa = 0;   // the first 19 significant digits
  int digits = 0;          // significant digits in `mantissa`
  bool truncated = false;  // a non-zero digit was dropped after the 19th
  bool is_integer = true;
  int64_t exponent = 0;  // value = mantissa * 10^exponent (when not truncated)
};

// Returns the end of the literal, or nullptr with *error_at / *error set.
inline const char* scan_parts(const char* p, const char* end, Parts& s, const char** error_at, const char** error) {
  if (*p == '-') {
    s.negative = true;
    if (++p == end) return *error_at = p, *error = "expected a digit after '-'", nullptr;
  }
  auto take = [&s](char c, bool fraction) {
    const unsigned d = static_cast<unsigned>(c - '0');
    if (s.digits < 19) {
      s.mantissa = s.mantissa * 10 + d;
      if (s.mantissa != 0) ++s.digits;
      if (fraction) --s.exponent;
    } else {
      if (d != 0) s.truncated = true;
      if (!fraction) ++s.exponent;
    }
  };
  if (*p == '0') {
    ++p;
  } else if (is_digit(*p)) {
    do take(*p++, false);
    while (p != end && is_digit(*p));
  } else {
    return *error_at = p, *error = "expected a digit", nullptr;
  }
  if (p != end && *p == '.') {
    s.is_integer = false;
    ++p;
    if (p == end || !is_digit(*p)) return *error_at = p, *error = "expected a digit after '.'", nullptr;
    do take(*p++, true);
    while (p != end && is_digit(*p));
  }
  if (p != end && (*p == 'e' || *p == 'E')) {
    s.is_integer = false;
    ++p;
    bool negative = false;
    if (p != end && (*p == '+' || *p == '-')) negative = *p++ == '-';
    if (p == end || !is_digit(*p)) return *error_at = p, *error = "expected a digit in the exponent", nullptr;
    int64_t e = 0;
    do {
      if (e < 100000000) e = e * 10 + (*p - '0');
    } while (++p != end && is_digit(*p));
    s.exponent += negative ? -e : e;
  }
  return p;
}

// The correctly rounded double of the JSON literal [begin, end).
inline double to_double(const char* begin, const char* end) {
  double v = 0;
  const auto r = std::from_chars(begin, end, v);
  if (r.ec == std::errc::result_out_of_range || r.ptr != end) {
    // Overflow (+-inf) or underflow (subnormal or zero): strtod gives the IEEE result, read in
    // the C locale whatever LC_NUMERIC says.
    static const locale_t c_locale = newlocale(LC_ALL_MASK, "C", static_cast<locale_t>(nullptr));
    const std::string text(begin, end);
    v = strtod_l(text.c_str(), nullptr, c_locale);
  }
  return v;
}

}  // namespace

const char* scan_number(const char* p, const char* end, Number& out, const char** error_at, const char** error) {
  Parts s;
  const char* q = scan_parts(p, end, s, error_at, error);
  if (q == nullptr) return nullptr;
  out.value = to_double(p, q);
  out.is_integer = s.is_integer;
  out.fits_int64 = false;
  out.integer = 0;
  if (s.is_integer && !s.truncated && s.exponent == 0) {
    // At most 19 digits; int64 holds up to 9223372036854775807 (and one more when negative).
    const uint64_t limit = static_cast<uint64_t>(std::numeric_limits<int64_t>::max()) + (s.negative ? 1 : 0);
    if (s.mantissa <= limit) {
      out.fits_int64 = true;
      out.integer = s.negative ? static_cast<int64_t>(0 - s.mantissa) : static_cast<int64_t>(s.mantissa);
    }
  }
  return q;
}

const char* scan_double(const char* p, const char* end, double& out) {
  // std::from_chars (Eisel-Lemire in libstdc++ >= 12) reads a superset of JSON's grammar; the
  // literal it consumed is then checked against JSON's rules: a digit after '-', no leading zero
  // before another digit, digits on both sides of '.' ("inf", "nan", "1.", ".5", "01" fail).
  const char* d = *p == '-' ? p + 1 : p;
  if (d == end || !is_digit(*d)) return nullptr;
  const auto r = std::from_chars(p, end, out);
  const char* q = r.ptr;
  if (r.ec == std::errc::invalid_argument) return nullptr;
  if (*d == '0' && d + 1 != q && is_digit(d[1])) return nullptr;
  for (const char* c = d + 1; c < q; ++c) {
    if (*c == '.') {
      if (c + 1 == q || !is_digit(c[1])) return nullptr;
      break;
    }
    if (*c == 'e' || *c == 'E') break;
  }
  if (r.ec == std::errc::result_out_of_range) out = to_double(p, q);  // +-inf or the subnormal / zero
  return q;
}

void append_double(std::string& out, double value) {
  // Formatted in place at the end of `out` (24 bytes hold any shortest double, 26 with ".0").
  const size_t at = out.size();
  out.resize(at + 26);
  char* begin = out.data() + at;
  char* end = std::to_chars(begin, begin + 24, value).ptr;
  bool integral = true;
  for (const char* c = begin; c != end; ++c) {
    if (*c == '.' || *c == 'e' || *c == 'n' || *c == 'i') integral = false;
  }
  if (integral) {
    *end++ = '.';
    *end++ = '0';
  }
  out.resize(static_cast<size_t>(end - out.data()));
}

void append_int(std::string& out, int64_t value) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof(buf), value);
  out.append(buf, r.ptr);
}

}  // namespace flexmap::io::json
