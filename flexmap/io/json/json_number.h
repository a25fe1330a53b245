#pragma once
// JSON numbers (RFC 8259 section 6): the grammar checked, the value correctly rounded
// (std::from_chars: Eisel-Lemire with an exact fallback in libstdc++ >= 12, about 25 ns a number
// here; strtod for overflow to +-inf and underflow). Used by json::Cursor and the result-file
// reader (docs/evaluation.md, "Result files at dataset scale").
#include <cstdint>
#include <string>

namespace flexmap::io::json {

struct Number {
  double value = 0;         // the value as a double (+-inf when the literal overflows, e.g. 1e400)
  bool is_integer = false;  // no fraction and no exponent ("12", "-3"; not "12.0" or "1e2")
  bool fits_int64 = false;  // is_integer and within int64
  int64_t integer = 0;      // the value when fits_int64
};

// Scans one number starting at `p` (which must be < end). On success returns the end of the
// literal and fills `out`; on a grammar error returns nullptr and sets *error_at / *error.
const char* scan_number(const char* p, const char* end, Number& out, const char** error_at, const char** error);

// The fast form used for point coordinates: the double only; nullptr on any grammar error (the
// caller re-reads the place with scan_number to word the error).
const char* scan_double(const char* p, const char* end, double& out);

// Appends the shortest text that reads back to exactly `value` (std::to_chars), with ".0" added to
// integral values so that readers keep them as floating point, like nlohmann's dump(). `value`
// must be finite.
void append_double(std::string& out, double value);
void append_int(std::string& out, int64_t value);

}  // namespace flexmap::io::json
