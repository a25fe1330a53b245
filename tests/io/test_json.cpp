#include <charconv>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "flexmap/io/json/json_cursor.h"
#include "flexmap/io/json/json_number.h"
#include "flexmap/io/json/json_stream.h"
#include "support/catch.h"

using namespace flexmap;
using namespace flexmap::io::json;

namespace {

// The double std::strtod reads (the reference: correctly rounded, with overflow and underflow).
double reference(const std::string& s) { return std::strtod(s.c_str(), nullptr); }

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// scan_double on the whole text: the double, and whether it consumed exactly the literal.
bool scan_exact(const std::string& s, double& v) {
  const char* q = scan_double(s.data(), s.data() + s.size(), v);
  return q == s.data() + s.size();
}

std::string syntax_error_of(const std::string& text) {
  try {
    Cursor c(text);
    c.skip_value();
    if (!c.at_end()) c.fail("trailing");
  } catch (const SyntaxError& e) {
    return e.message + " @" + std::to_string(e.offset);
  }
  return "ok";
}

}  // namespace

TEST_CASE("JSON numbers convert bit-identically to strtod", "[core][json]") {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> coord(-60, 60);
  char buf[64];
  int64_t checked = 0, mismatched = 0;
  auto check = [&](const std::string& s) {
    double v = 0;
    ++checked;
    if (!scan_exact(s, v) || !same_bits(v, reference(s))) {
      if (++mismatched <= 5) FAIL_CHECK(s << " -> " << v << " vs " << reference(s));
    }
  };
  for (int i = 0; i < 200000; ++i) {
    // Shortest forms of coordinates (the files' common case), of arbitrary finite doubles, and
    // long decimal expansions (19+ digits: the slow path) and random 19-digit mantissas with
    // exponents around the extended path's limits (its double-rounding guard).
    const double c = coord(rng);
    check(std::string(buf, std::to_chars(buf, buf + sizeof buf, c).ptr));
    uint64_t bits = rng();
    double any = 0;
    std::memcpy(&any, &bits, sizeof any);
    if (std::isfinite(any)) {
      check(std::string(buf, std::to_chars(buf, buf + sizeof buf, any).ptr));
      std::snprintf(buf, sizeof buf, "%.25g", any);
      check(buf);
    }
    std::snprintf(buf, sizeof buf, "%llue%d", static_cast<unsigned long long>(rng() % 10000000000000000000ull),
                  static_cast<int>(rng() % 70) - 35);
    check(buf);
  }
  for (const char* s : {"0", "-0", "0.0", "1e400", "-1e400", "1e-400", "4.9e-324", "2.2250738585072011e-308",
                        "9007199254740993", "9007199254740992.5", "123456789012345678901234567890", "0.1", "1e22",
                        "1e23", "1E+2", "1e-2", "0.000000000000000000000000000001", "17976931348623157e292"}) {
    check(s);
  }
  CHECK(checked > 500000);
  CHECK(mismatched == 0);
  double neg_zero = 1;
  REQUIRE(scan_exact("-0", neg_zero));
  CHECK(std::signbit(neg_zero));
}

TEST_CASE("JSON number grammar and integers", "[core][json]") {
  Number n;
  const char* at = nullptr;
  const char* error = nullptr;
  auto scan = [&](const std::string& s) {
    const char* q = scan_number(s.data(), s.data() + s.size(), n, &at, &error);
    return q == nullptr ? std::string("error: ") + error : std::string(s.data(), q);
  };
  CHECK(scan("12") == "12");
  CHECK(n.is_integer);
  CHECK(n.fits_int64);
  CHECK(n.integer == 12);
  CHECK(scan("-9223372036854775808") == "-9223372036854775808");
  CHECK(n.fits_int64);
  CHECK(n.integer == INT64_MIN);
  CHECK(scan("9223372036854775808") == "9223372036854775808");
  CHECK(n.is_integer);
  CHECK_FALSE(n.fits_int64);
  CHECK(scan("12.0") == "12.0");
  CHECK_FALSE(n.is_integer);
  CHECK(scan("1e2") == "1e2");
  CHECK_FALSE(n.is_integer);
  CHECK(n.value == 100);
  CHECK(scan("01") == "0");  // the literal ends after the 0; the caller rejects the "1"
  CHECK(scan("-") == "error: expected a digit after '-'");
  CHECK(scan("1.") == "error: expected a digit after '.'");
  CHECK(scan("1e") == "error: expected a digit in the exponent");
  CHECK(scan("1e+") == "error: expected a digit in the exponent");
  CHECK(scan(".5") == "error: expected a digit");
  CHECK(scan("+1") == "error: expected a digit");
}

TEST_CASE("shortest doubles round-trip with nlohmann's integral spelling", "[core][json]") {
  std::mt19937_64 rng(3);
  for (int i = 0; i < 100000; ++i) {
    uint64_t bits = rng();
    double v = 0;
    std::memcpy(&v, &bits, sizeof v);
    if (!std::isfinite(v)) continue;
    std::string s;
    append_double(s, v);
    double back = 0;
    REQUIRE(scan_exact(s, back));
    REQUIRE(same_bits(back, v));
  }
  std::string s;
  append_double(s, 3.0);
  s += ' ';
  append_double(s, -0.5);
  s += ' ';
  append_double(s, 1e300);
  CHECK(s == "3.0 -0.5 1e+300");
}

TEST_CASE("the cursor reads strings, escapes and UTF-8 and rejects what JSON forbids", "[core][json]") {
  Cursor c(R"("a\"b\\c\/\n\u00e9\ud83d\ude00" "x")");
  CHECK(c.read_string() == "a\"b\\c/\n\xc3\xa9\xf0\x9f\x98\x80");
  CHECK(c.read_string() == "x");
  CHECK(c.at_end());
  CHECK_THAT(syntax_error_of("\"a\x01\""), Catch::Contains("control character"));
  CHECK_THAT(syntax_error_of("\"\xff\""), Catch::Contains("invalid UTF-8"));
  CHECK_THAT(syntax_error_of("\"\xed\xa0\x80\""), Catch::Contains("invalid UTF-8"));  // an encoded surrogate
  CHECK_THAT(syntax_error_of(R"("\ud800")"), Catch::Contains("high surrogate"));
  CHECK_THAT(syntax_error_of(R"("\q")"), Catch::Contains("invalid escape"));
  CHECK_THAT(syntax_error_of(R"("\u12")"), Catch::Contains("\\u escape"));
  CHECK_THAT(syntax_error_of("\"abc"), Catch::Contains("end of input inside a string"));
  CHECK(syntax_error_of(R"({"a": [1, 2.5, -3e2, true, false, null, {"b": "c"}], "d": {}})") == "ok");
  CHECK_THAT(syntax_error_of("[1, 2,]"), Catch::Contains("expected a value after ','") && Catch::Contains("@6"));
  CHECK_THAT(syntax_error_of("[1 2]"), Catch::Contains("expected ',' or ']'"));
  CHECK_THAT(syntax_error_of("{\"a\" 1}"), Catch::Contains("expected ':'"));
  CHECK_THAT(syntax_error_of("{1: 2}"), Catch::Contains("expected a key"));
  CHECK_THAT(syntax_error_of("[01]"), Catch::Contains("expected ',' or ']'"));
  CHECK_THAT(syntax_error_of("[tru]"), Catch::Contains("invalid literal"));
  CHECK_THAT(syntax_error_of("[1] x"), Catch::Contains("trailing"));
  CHECK_THAT(syntax_error_of(std::string(200, '[') + std::string(200, ']')),
             Catch::Contains("nesting deeper than 128"));
  CHECK(syntax_error_of(std::string(128, '[') + std::string(128, ']')) == "ok");
}

TEST_CASE("the cursor's point fast path leaves anything else untouched", "[core][json]") {
  Cursor c(" [1.5 , -2e1] [1, \"x\"]");
  double x = 0, y = 0;
  REQUIRE(c.try_read_pair(x, y));
  CHECK(x == 1.5);
  CHECK(y == -20);
  const uint64_t before = c.offset();
  CHECK_FALSE(c.try_read_pair(x, y));
  CHECK(c.offset() == before);
  CHECK(c.peek_type() == Type::kArray);
}

TEST_CASE("a stream cuts a long array into chunks of whole elements across blocks", "[core][json]") {
  std::string text = "{\"meta\": {\"k\": [1, 2]},\n \"frames\": [";
  std::vector<std::string> elements;
  std::mt19937 rng(11);
  for (int i = 0; i < 300; ++i) {
    std::string e = "{\"s\": \"f" + std::to_string(i) + " \\\" ] } [\", \"v\": [";
    const int n = static_cast<int>(rng() % 40);
    for (int k = 0; k < n; ++k) e += (k ? ", [" : "[") + std::to_string(k) + ", " + std::to_string(rng() % 1000) + "]";
    e += "]}";
    if (i % 17 == 0) e = std::to_string(i);  // scalars are elements too
    if (i % 29 == 0) e = "\"str]" + std::to_string(i) + "\"";
    elements.push_back(e);
    text += (i ? ",\n  " : "\n  ") + e;
  }
  text += "\n]}";
  for (const size_t block : {size_t{64}, size_t{1000}, size_t{1} << 20}) {
    Stream s = Stream::from_text(text, block);
    s.expect('{', "{");
    CHECK(s.capture_value() == "\"meta\"");
    s.expect(':', ":");
    CHECK(s.capture_value() == "{\"k\": [1, 2]}");
    s.expect(',', ",");
    CHECK(s.capture_value() == "\"frames\"");
    s.expect(':', ":");
    std::vector<std::string> got;
    size_t chunks = 0;
    const size_t count = s.stream_array([&](ArrayChunk&& chunk) {
      CHECK(chunk.first_index == got.size());
      for (size_t i = 0; i < chunk.spans.size(); ++i) {
        got.emplace_back(chunk.element(i));
        // Offsets are absolute.
        CHECK(text.compare(chunk.offset(i), got.back().size(), got.back()) == 0);
      }
      ++chunks;
    });
    s.expect('}', "}");
    CHECK(s.peek() == '\0');
    CHECK(count == elements.size());
    CHECK(got == elements);
    if (block == 64) CHECK(chunks > 50);
    if (block == (size_t{1} << 20)) CHECK(chunks == 1);
  }
  // Line and column of an offset.
  Stream s = Stream::from_text(text);
  const size_t second_line = text.find('\n') + 1;
  CHECK(s.line_column(second_line + 3) == std::make_pair(uint64_t{2}, uint64_t{4}));
  CHECK(s.line_column(0) == std::make_pair(uint64_t{1}, uint64_t{1}));
}

TEST_CASE("a stream reports structural problems at their offset", "[core][json]") {
  auto error_of = [](const std::string& text) {
    try {
      Stream s = Stream::from_text(text, 64);
      s.stream_array([](ArrayChunk&&) {});
    } catch (const SyntaxError& e) {
      return e.message + " @" + std::to_string(e.offset);
    }
    return std::string("ok");
  };
  CHECK(error_of("[]") == "ok");
  CHECK(error_of("[{\"a\": 1}, [2]]") == "ok");
  CHECK_THAT(error_of("[{\"a\": 1}"), Catch::Contains("expected ',' or ']'"));
  CHECK_THAT(error_of("[{\"a\": [1}"), Catch::Contains("end of input inside an array element"));
  CHECK_THAT(error_of("[{}, ]"), Catch::Contains("expected a value after ','"));
  CHECK_THAT(error_of("[{} {}]"), Catch::Contains("expected ',' or ']'") && Catch::Contains("@4"));
  CHECK_THAT(error_of("{}"), Catch::Contains("expected '['"));
  CHECK_THAT(error_of("[" + std::string(1000, '[')),
             Catch::Contains("nesting deeper than 128") && Catch::Contains("@129"));
}

TEST_CASE("a stream refuses a value longer than its limit at the value's start", "[core][json]") {
  // Limit 1000 bytes, blocks of 64: the element at offset 12 (3000 bytes) is refused before the
  // buffer grows past limit + one block; shorter elements around it pass.
  const std::string big = "\"" + std::string(3000, 'x') + "\"";
  const std::string text = "[\"short\",  " + big + ", 1]";
  size_t seen = 0;
  try {
    Stream s = Stream::from_text(text, 64, 1000);
    s.stream_array([&](ArrayChunk&& chunk) { seen += chunk.spans.size(); });
    FAIL("no error");
  } catch (const SyntaxError& e) {
    CHECK_THAT(e.message, Catch::Contains("a single value longer than 1000 bytes"));
    CHECK(e.offset == 11);
  }
  CHECK(seen == 1);  // the element before it was handed out first
  // A value at the limit reads; the same limit holds for captured values.
  const std::string at_limit = "[" + std::string(900, '1') + "]";
  Stream ok = Stream::from_text(at_limit, 64, 1000);
  CHECK(ok.stream_array([](ArrayChunk&&) {}) == 1);
  const std::string object = "{\"k\": " + big + "}";
  Stream captured = Stream::from_text(object, 64, 1000);
  captured.expect('{', "{");
  CHECK(captured.capture_value() == "\"k\"");
  captured.expect(':', ":");
  CHECK_THROWS_AS(captured.capture_value(), SyntaxError);
  // An unterminated string is the usual way to get there: it is refused at its opening quote.
  try {
    const std::string unterminated = "[1, \"" + std::string(5000, 'y');
    Stream s = Stream::from_text(unterminated, 64, 1000);
    s.stream_array([](ArrayChunk&&) {});
    FAIL("no error");
  } catch (const SyntaxError& e) {
    CHECK(e.offset == 4);
  }
  CHECK(flexmap::io::json::kMaxValueBytes == size_t{256} << 20);
}
