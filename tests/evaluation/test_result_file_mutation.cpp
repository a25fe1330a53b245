// Seeded mutation test of the result-file reader (docs/evaluation.md): thousands of truncated,
// bit-flipped, byte-replaced, spliced, deeply nested, wrongly typed and huge-number variants of a
// small valid file. Each one either parses or gives a flexmap::Error (kInput) naming the file; none
// crashes, hangs or throws anything else (run under FLEXMAP_SANITIZE=address too). Syntax verdicts
// agree with nlohmann's parser: a variant nlohmann accepts as JSON is never called malformed.
#include <functional>
#include <random>

#include "flexmap/core/error.h"
#include "flexmap/evaluation/maptr_results.h"
#include "flexmap/evaluation/result_file.h"
#include "support/catch.h"
#include "support/eval_test_utils.h"

using namespace flexmap;
using namespace flexmap::evaluation;

namespace {

// One seeded mutation of `text`.
std::string mutate(const std::string& text, std::mt19937& rng) {
  std::string t = text;
  auto pos = [&](size_t n) { return static_cast<size_t>(rng() % std::max<size_t>(n, 1)); };
  static const std::vector<std::string> tokens = {
      "{",     "}",    "[",     "]",       ",",        ":",      "\"",     "\\",
      "null",  "true", "-",     "0",       "1e999999", "-1e400", "1e-400", "99999999999999999999999",
      "\"x\"", "[[",   "\\u12", "\\ud800", "\xff",     "\x01",   "0.5",    "NaN",
      " ",     "\n"};
  switch (rng() % 9) {
    case 0:  // truncation
      t.resize(pos(t.size()));
      break;
    case 1:  // bit flips
      for (int i = 0, n = 1 + static_cast<int>(rng() % 4); i < n && !t.empty(); ++i)
        t[pos(t.size())] ^= static_cast<char>(1 << (rng() % 8));
      break;
    case 2: {  // a structural or hostile token in place of a byte
      if (!t.empty()) t.replace(pos(t.size()), 1, tokens[rng() % tokens.size()]);
      break;
    }
    case 3: {  // a token inserted
      t.insert(pos(t.size() + 1), tokens[rng() % tokens.size()]);
      break;
    }
    case 4: {  // a span deleted
      const size_t a = pos(t.size()), n = pos(64);
      t.erase(a, n);
      break;
    }
    case 5: {  // a span duplicated elsewhere
      const size_t a = pos(t.size()), n = pos(200), b = pos(t.size());
      t.insert(b, t.substr(a, n));
      break;
    }
    case 6: {  // deep nesting
      const size_t depth = 100 + pos(5000);
      t.insert(pos(t.size()), std::string(depth, rng() % 2 ? '[' : '{'));
      break;
    }
    case 7: {  // a number replaced by a huge, tiny, typed or malformed value
      size_t a = t.find_first_of("0123456789", pos(t.size()));
      if (a == std::string::npos) break;
      size_t b = t.find_first_not_of("0123456789.e-+", a);
      static const std::vector<std::string> values = {
          "1e309", "-1e99999", "\"1\"", "[]", "{}", "true", "1.5", "18446744073709551616", "-", "0x10", "1.e5", "00"};
      t.replace(a, b - a, values[rng() % values.size()]);
      break;
    }
    default: {  // a length change: an element's points cut to one or none
      const size_t a = t.find("\"points\": [", pos(t.size()));
      if (a == std::string::npos) break;
      const size_t b = t.find("]]", a);
      if (b == std::string::npos) break;
      t.replace(a, b + 2 - a, rng() % 2 ? "\"points\": [[1, 2]]" : "\"points\": []");
    }
  }
  return t;
}

// How a mutant ended: read, refused as malformed JSON, refused for nesting too deep, or refused
// by a check; every refusal an input error starting with the file name, and malformed only when
// the text is not JSON.
enum class Outcome { kParsed, kMalformed, kDeep, kSchema };
Outcome outcome_of(const std::function<void()>& parse, const std::string& text, int index) {
  const bool valid_json = nlohmann::json::accept(text);
  try {
    parse();
    CHECK(valid_json);
    return Outcome::kParsed;
  } catch (const Error& e) {
    const std::string what = e.what();
    INFO("mutant " << index << ": " << what);
    CHECK(e.kind() == ErrorKind::kInput);
    CHECK(what.rfind("mutant.json", 0) == 0);
    const bool says_malformed = what.find("malformed JSON") != std::string::npos;
    const bool too_deep = what.find("nesting deeper") != std::string::npos;
    if (says_malformed && !too_deep) CHECK_FALSE(valid_json);
    return too_deep ? Outcome::kDeep : says_malformed ? Outcome::kMalformed : Outcome::kSchema;
  }
}

}  // namespace

TEST_CASE("mutated result files give clear errors, never a crash", "[evaluation][result_file][mutation]") {
  int parsed = 0, malformed = 0, schema = 0, deep = 0;
  for (const FileKind kind : {FileKind::kPredictions, FileKind::kGroundTruth}) {
    const std::string base = format_result_file(testing::random_file(21, 12, 3, 6, kind), kind);
    std::mt19937 rng(kind == FileKind::kPredictions ? 2024 : 2025);
    for (int i = 0; i < 2500; ++i) {
      const std::string text = mutate(base, rng);
      ReadSettings o;
      o.num_threads = i % 3 == 0 ? 2 : 1;
      o.block_bytes = i % 2 == 0 ? 256 : (size_t{1} << 20);
      switch (outcome_of([&] { parse_result_text(text, kind, "mutant.json", o); }, text, i)) {
        case Outcome::kParsed:
          ++parsed;
          break;
        case Outcome::kMalformed:
          ++malformed;
          break;
        case Outcome::kDeep:
          ++deep;
          break;
        case Outcome::kSchema:
          ++schema;
          break;
      }
    }
  }
  // Every kind of outcome happens (the test can fail if a mutation class stops biting).
  CHECK(parsed > 100);
  CHECK(malformed > 1000);
  CHECK(schema > 300);
  CHECK(deep > 100);
}

TEST_CASE("mutated MapTR result files give clear errors, never a crash", "[evaluation][maptr][mutation]") {
  // A file as MapTR's _format_bbox writes it: 12 samples x 6 vectors x 20 points.
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> coord(-30, 30);
  const char* names[] = {"divider", "ped_crossing", "boundary"};
  nlohmann::json results = nlohmann::json::array();
  for (int s = 0; s < 12; ++s) {
    nlohmann::json vectors = nlohmann::json::array();
    for (int v = 0; v < 6; ++v) {
      nlohmann::json pts = nlohmann::json::array();
      for (int k = 0; k < 20; ++k) pts.push_back({coord(gen), coord(gen)});
      vectors.push_back(
          {{"pts", pts}, {"pts_num", 20}, {"cls_name", names[v % 3]}, {"type", v % 3}, {"confidence_level", 0.5}});
    }
    results.push_back({{"sample_token", "token" + std::to_string(s)}, {"vectors", vectors}});
  }
  const std::string base = nlohmann::json{{"meta", {{"use_camera", true}}}, {"results", results}}.dump();
  const std::vector<std::string> classes = {"divider", "ped_crossing", "boundary"};
  REQUIRE(parse_maptr_results(base, classes, "mutant.json").frames.size() == 12);
  int parsed = 0, malformed = 0, schema = 0;
  std::mt19937 rng(2026);
  for (int i = 0; i < 3000; ++i) {
    const std::string text = mutate(base, rng);
    const Outcome o = outcome_of([&] { parse_maptr_results(text, classes, "mutant.json"); }, text, i);
    (o == Outcome::kParsed ? parsed : o == Outcome::kSchema ? schema : malformed) += 1;
  }
  CHECK(parsed > 50);
  CHECK(malformed > 500);
  CHECK(schema > 100);
  WARN("MapTR result mutants: " << parsed << " read, " << malformed << " malformed, " << schema
                                << " refused by a check");
}
