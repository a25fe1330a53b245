// Seeded mutation test of the Arrow IPC reader (docs/reliability.md): thousands of truncated,
// bit-flipped, length-corrupted and spliced variants of the fixture log's three Feather files
// (LZ4_FRAME) and of a writer-made file with every column type (uncompressed, several batches).
// Each variant ends in a table or in flexmap::Error naming the file: no crash, no hang, no read
// out of bounds (scripts/test.sh --sanitize runs this under AddressSanitizer), no absurd allocation.
#include <chrono>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "flexmap/core/error.h"
#include "flexmap/io/arrow/arrow_reader.h"
#include "flexmap/io/arrow/arrow_writer.h"
#include "support/catch.h"
#include "support/fixtures.h"
#include "support/mutation.h"

using namespace flexmap;
using namespace flexmap::io::arrow;
using testing::mutate_binary;
using testing::read_bytes;

namespace {

std::string writer_made() {
  Table t("writer");
  std::vector<int64_t> ints;
  std::vector<double> floats;
  std::vector<std::string> names;
  std::vector<bool> flags;
  for (int i = 0; i < 40; ++i) {
    ints.push_back(i * 977 - 300);
    floats.push_back(i * 0.25);
    names.push_back("sensor_" + std::to_string(i % 7));
    flags.push_back(i % 3 == 0);
  }
  t.add(Column::strings("sensor_name", names).set_null(3))
      .add(Column::integers("timestamp_ns", ColumnType::kInt64, ints))
      .add(Column::integers("width_px", ColumnType::kUInt16, ints))
      .add(Column::integers("i8", ColumnType::kInt8, ints))
      .add(Column::floats("qw", ColumnType::kFloat64, floats).set_null(5))
      .add(Column::floats("h", ColumnType::kFloat16, floats))
      .add(Column::floats("f", ColumnType::kFloat32, floats))
      .add(Column::strings("large", names, true))
      .add(Column::bools("flag", flags).set_null(7));
  ArrowWriteSettings options;
  options.compression = ArrowCompression::kNone;
  options.rows_per_batch = 16;
  return serialize_arrow_file(t, options);
}

// Reads every value of a table, so a bad offset that got through would show under ASan.
size_t touch(const Table& t) {
  size_t sum = 0;
  for (const Column& c : t.columns()) {
    for (int64_t r = 0; r < c.size(); ++r) {
      if (c.is_null(r)) continue;
      if (is_string(c.type())) {
        sum += c.text(r).size();
      } else if (c.type() == ColumnType::kBool) {
        sum += c.flag(r);
      } else {
        sum += static_cast<size_t>(c.number(r) != 0);
      }
    }
  }
  return sum;
}

}  // namespace

TEST_CASE("seeded mutations of Feather files end in a table or an error naming the file", "[data][av2][mutation]") {
  const std::string log = testing::fixture_dir() + "/av2/val/7fab2350-7eaf-3b7e-a39d-6937a4c1bede";
  const std::vector<std::pair<std::string, std::string>> originals = {
      {"intrinsics.feather", read_bytes(log + "/calibration/intrinsics.feather")},
      {"egovehicle_SE3_sensor.feather", read_bytes(log + "/calibration/egovehicle_SE3_sensor.feather")},
      {"city_SE3_egovehicle.feather", read_bytes(log + "/city_SE3_egovehicle.feather")},
      {"writer_made.feather", writer_made()}};
  std::mt19937_64 rng(20261217);
  const int per_file = 1500;
  int refused = 0, read = 0;
  double worst_ms = 0;
  for (const auto& [name, original] : originals) {
    REQUIRE(original.size() > 1000);
    for (int i = 0; i < per_file; ++i) {
      const std::string bytes = mutate_binary(original, rng, i % 5);
      const auto start = std::chrono::steady_clock::now();
      try {
        const Table t = parse_arrow_file(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), name);
        touch(t);
        ++read;
      } catch (const Error& e) {
        if (std::string(e.what()).rfind(name + ": ", 0) != 0)
          FAIL("variant " << i << " of " << name << ": " << e.what());
        ++refused;
      }
      worst_ms = std::max(worst_ms,
                          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    }
  }
  INFO("refused " << refused << ", read " << read << ", slowest variant " << worst_ms << " ms");
  // Most damage is detected (LZ4 checksums, offsets, counts); what is read had its damage in values
  // or in metadata the reader does not use (the pandas schema metadata, the leading schema message).
  CHECK(refused > 2 * per_file);
  CHECK(worst_ms < 2000);  // nothing loops: the largest file reads in ~1 ms
}
