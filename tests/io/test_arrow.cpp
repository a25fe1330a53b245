// The Arrow IPC (Feather v2) reader and writer: the real AV2 files of the fixture log read as its
// README says, every supported column type round-trips (nulls, several batches, uncompressed and
// LZ4_FRAME), and what is not supported is refused with the file and the column named.
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "flexmap/core/error.h"
#include "flexmap/io/arrow/arrow_format.h"
#include "flexmap/io/arrow/arrow_reader.h"
#include "flexmap/io/arrow/arrow_writer.h"
#include "support/catch.h"
#include "support/fixtures.h"

using namespace flexmap;
using namespace flexmap::io::arrow;

namespace {

std::string fixture_log() { return testing::fixture_dir() + "/av2/val/7fab2350-7eaf-3b7e-a39d-6937a4c1bede"; }

Table parse(const std::string& bytes, const std::string& source = "mem.feather") {
  return parse_arrow_file(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), source);
}

// A table with every supported type, edge values and a few nulls.
Table every_type(int64_t rows) {
  std::mt19937_64 rng(7);
  std::vector<int64_t> i8, i16, i32, i64, u8, u16, u32;
  std::vector<uint64_t> u64;
  std::vector<double> f16, f32, f64;
  std::vector<std::string> s;
  std::vector<bool> b;
  for (int64_t r = 0; r < rows; ++r) {
    i8.push_back(r % 2 ? -128 : 127);
    i16.push_back(-32768 + r * 37);
    i32.push_back(r % 3 == 0 ? std::numeric_limits<int32_t>::min() : static_cast<int32_t>(rng()));
    i64.push_back(r == 0   ? std::numeric_limits<int64_t>::min()
                  : r == 1 ? std::numeric_limits<int64_t>::max()
                           : static_cast<int64_t>(rng()));
    u8.push_back(255 - r % 256);
    u16.push_back(r * 1000 % 65536);
    u32.push_back(static_cast<int64_t>(rng() % 4294967296ull));
    u64.push_back(r == 0 ? std::numeric_limits<uint64_t>::max() : rng());
    f16.push_back(r == 0 ? 65504.0 : r == 1 ? -0.000061035156 : std::ldexp(static_cast<double>(r % 1024 + 1024), -10));
    f32.push_back(r == 0 ? std::numeric_limits<float>::infinity() : static_cast<float>(r) * 0.125f);
    f64.push_back(r == 0 ? -0.0 : 1.0 / (r + 1.0));
    s.push_back(r % 4 == 0 ? "" : "ring_cam_" + std::to_string(r) + (r % 5 == 0 ? " \xc3\xa9t\xc3\xa9" : ""));
    b.push_back(r % 3 == 1);
  }
  Table t("every_type");
  t.add(Column::integers("i8", ColumnType::kInt8, i8))
      .add(Column::integers("i16", ColumnType::kInt16, i16))
      .add(Column::integers("i32", ColumnType::kInt32, i32))
      .add(Column::integers("i64", ColumnType::kInt64, i64))
      .add(Column::integers("u8", ColumnType::kUInt8, u8))
      .add(Column::integers("u16", ColumnType::kUInt16, u16))
      .add(Column::integers("u32", ColumnType::kUInt32, u32))
      .add(Column::uint64s("u64", u64))
      .add(Column::floats("f16", ColumnType::kFloat16, f16))
      .add(Column::floats("f32", ColumnType::kFloat32, f32))
      .add(Column::floats("f64", ColumnType::kFloat64, f64).set_null(rows > 2 ? 2 : 0))
      .add(Column::strings("utf8", s).set_null(rows - 1))
      .add(Column::strings("large_utf8", s, true))
      .add(Column::bools("bool", b).set_null(0));
  return t;
}

void require_equal(const Table& a, const Table& b) {
  REQUIRE(a.num_rows() == b.num_rows());
  REQUIRE(a.columns().size() == b.columns().size());
  for (size_t k = 0; k < a.columns().size(); ++k) {
    const Column& x = a.columns()[k];
    const Column& y = b.columns()[k];
    INFO("column " << x.name());
    CHECK(x.name() == y.name());
    CHECK(x.type() == y.type());
    CHECK(x.validity() == y.validity());
    for (int64_t r = 0; r < x.size(); ++r) {
      if (x.is_null(r)) continue;
      if (is_string(x.type())) {
        CHECK(x.text(r) == y.text(r));
      } else if (x.type() == ColumnType::kBool) {
        CHECK(x.flag(r) == y.flag(r));
      } else if (x.type() == ColumnType::kUInt64) {
        CHECK(x.uint64(r) == y.uint64(r));
      } else if (is_integer(x.type())) {
        CHECK(x.integer(r) == y.integer(r));
      } else {
        const double u = x.number(r), v = y.number(r);
        CHECK(std::memcmp(&u, &v, sizeof(double)) == 0);  // bit-exact, -0.0 and infinity included
      }
    }
  }
}

}  // namespace

TEST_CASE("the AV2 fixture's Feather files read as its README states", "[data][av2][arrow]") {
  const Table intrinsics = read_arrow_file(fixture_log() + "/calibration/intrinsics.feather");
  CHECK(intrinsics.compression == "lz4_frame");
  REQUIRE(intrinsics.num_rows() == 9);
  CHECK(intrinsics.strings("sensor_name") ==
        std::vector<std::string>{"ring_front_center", "ring_front_left", "ring_front_right", "ring_rear_left",
                                 "ring_rear_right", "ring_side_left", "ring_side_right", "stereo_front_left",
                                 "stereo_front_right"});
  CHECK(intrinsics.column("fx_px").type() == ColumnType::kFloat64);
  CHECK(intrinsics.column("width_px").type() == ColumnType::kUInt16);
  const auto fx = intrinsics.numbers("fx_px"), fy = intrinsics.numbers("fy_px");
  CHECK(fx[0] == Approx(1776.04).margin(0.005));
  CHECK(fy[0] == Approx(1776.04).margin(0.005));
  CHECK(intrinsics.numbers("cx_px")[0] == Approx(777.99).margin(0.005));
  CHECK(intrinsics.numbers("cy_px")[0] == Approx(1013.52).margin(0.005));
  CHECK(fx[1] == Approx(1687.53).margin(0.005));
  const auto width = intrinsics.integers("width_px"), height = intrinsics.integers("height_px");
  CHECK(width[0] == 1550);
  CHECK(height[0] == 2048);
  for (int i = 1; i < 7; ++i) {
    CHECK(width[static_cast<size_t>(i)] == 2048);
    CHECK(height[static_cast<size_t>(i)] == 1550);
  }

  const Table extrinsics = read_arrow_file(fixture_log() + "/calibration/egovehicle_SE3_sensor.feather");
  REQUIRE(extrinsics.num_rows() == 11);
  const auto names = extrinsics.strings("sensor_name");
  CHECK(std::vector<std::string>(names.begin(), names.begin() + 9) == intrinsics.strings("sensor_name"));
  CHECK(names[9] == "up_lidar");
  CHECK(names[10] == "down_lidar");
  for (const char* c : {"qw", "qx", "qy", "qz", "tx_m", "ty_m", "tz_m"}) CHECK(extrinsics.column(c).null_count() == 0);

  const Table poses = read_arrow_file(fixture_log() + "/city_SE3_egovehicle.feather");
  CHECK(poses.compression == "lz4_frame");
  REQUIRE(poses.num_rows() == 2706);
  CHECK(poses.column("timestamp_ns").type() == ColumnType::kInt64);
  const auto ts = poses.integers("timestamp_ns");
  const auto qw = poses.numbers("qw"), qx = poses.numbers("qx"), qy = poses.numbers("qy"), qz = poses.numbers("qz");
  for (size_t i = 0; i < ts.size(); ++i) {
    if (i > 0) CHECK(ts[i] > ts[i - 1]);
    CHECK(qw[i] * qw[i] + qx[i] * qx[i] + qy[i] * qy[i] + qz[i] * qz[i] == Approx(1.0).margin(1e-9));
  }
  CHECK(ts.front() == 315966253572412942);  // ns; the log spans 15.95 s
  CHECK(ts.back() == 315966269522412935);
}

TEST_CASE("every supported column type round-trips through the writer", "[data][av2][arrow]") {
  const Table t = every_type(23);
  for (auto compression : {ArrowCompression::kNone, ArrowCompression::kLz4Frame}) {
    for (int64_t batch : {int64_t{0}, int64_t{1}, int64_t{5}}) {
      INFO("compression " << static_cast<int>(compression) << ", rows per batch " << batch);
      ArrowWriteSettings options;
      options.compression = compression;
      options.rows_per_batch = batch;
      const Table back = parse(serialize_arrow_file(t, options));
      CHECK(back.num_batches == (batch == 0 ? 1 : (23 + batch - 1) / batch));
      CHECK(back.compression == (compression == ArrowCompression::kNone ? "uncompressed" : "lz4_frame"));
      require_equal(t, back);
    }
  }
  // Incompressible values take the raw path (-1 length) of a compressed file.
  std::mt19937_64 rng(3);
  std::vector<int64_t> noise(4096);
  for (auto& v : noise) v = static_cast<int64_t>(rng());
  Table n("noise");
  n.add(Column::integers("v", ColumnType::kInt64, noise));
  const std::string bytes = serialize_arrow_file(n);
  CHECK(bytes.size() < noise.size() * 8 + 1024);
  require_equal(n, parse(bytes));
  // An empty table.
  Table e("empty");
  e.add(Column::floats("x", ColumnType::kFloat64, {})).add(Column::strings("s", {}));
  const Table eb = parse(serialize_arrow_file(e));
  CHECK(eb.num_rows() == 0);
  CHECK(eb.columns().size() == 2);
}

TEST_CASE("the fixture's tables survive a rewrite by the writer bit for bit", "[data][av2][arrow]") {
  for (const char* file : {"/calibration/intrinsics.feather", "/calibration/egovehicle_SE3_sensor.feather",
                           "/city_SE3_egovehicle.feather"}) {
    INFO(file);
    const Table original = read_arrow_file(fixture_log() + file);
    ArrowWriteSettings options;
    options.rows_per_batch = 1000;
    require_equal(original, parse(serialize_arrow_file(original, options)));
  }
}

TEST_CASE("half precision conversions round to nearest even", "[data][av2][arrow]") {
  CHECK(half_to_float(0x3c00) == 1.0f);
  CHECK(half_to_float(0xc000) == -2.0f);
  CHECK(half_to_float(0x7bff) == 65504.0f);
  CHECK(half_to_float(0x0001) == std::ldexp(1.0f, -24));
  CHECK(std::isinf(half_to_float(0x7c00)));
  CHECK(std::isnan(half_to_float(0x7e00)));
  CHECK(float_to_half(1.0f) == 0x3c00);
  CHECK(float_to_half(65520.0f) == 0x7c00);                      // rounds up to infinity
  CHECK(float_to_half(1.0f + std::ldexp(1.0f, -11)) == 0x3c00);  // a tie to even: down
  CHECK(float_to_half(std::ldexp(1.0f, -25) * 3) == 0x0002);     // subnormal 1.5 ulp ties to 2
  for (uint32_t h = 0; h < 0x7c00; ++h) CHECK(float_to_half(half_to_float(static_cast<uint16_t>(h))) == h);
}

TEST_CASE("value accessors name the file, the column and the row", "[data][av2][arrow]") {
  const Table t = parse(serialize_arrow_file(every_type(5)), "calib.feather");
  CHECK_THROWS_WITH(t.column("fx_px"),
                    Catch::Contains("calib.feather: no column 'fx_px'") && Catch::Contains("i8, i16"));
  CHECK_THROWS_WITH(t.numbers("f64"),
                    Catch::Contains("calib.feather: column 'f64' (float64), row 2: the value is null"));
  CHECK_THROWS_WITH(t.integers("u64"),
                    Catch::Contains("column 'u64' (uint64), row 0") && Catch::Contains("does not fit int64"));
  CHECK_THROWS_WITH(t.strings("i8"), Catch::Contains("a string column is expected"));
  CHECK_THROWS_WITH(t.numbers("utf8"), Catch::Contains("a numeric column is expected"));
  CHECK(t.column("u64").uint64(0) == std::numeric_limits<uint64_t>::max());
}

TEST_CASE("unsupported files and columns are refused with the file and the column named", "[data][av2][arrow]") {
  namespace fmt = format;
  Table t("t");
  t.add(Column::floats("fx_px", ColumnType::kFloat64, {1.0, 2.0})).add(Column::strings("sensor_name", {"a", "b"}));
  ArrowWriteSettings lz4;
  auto fields = [&] {
    return std::vector<io::flatbuffer::TableBuilder>{arrow_detail::field(t.columns()[0]),
                                                     arrow_detail::field(t.columns()[1])};
  };
  const auto batch = arrow_detail::encode_batch(t, 0, 2, lz4);

  SECTION("ZSTD") {
    const std::string f = arrow_detail::assemble_file(arrow_detail::schema(fields()),
                                                      {arrow_detail::encode_batch(t, 0, 2, lz4, fmt::kZstd)});
    CHECK_THROWS_WITH(parse(f, "poses.feather"),
                      Catch::Contains("poses.feather") && Catch::Contains("column 'fx_px'") && Catch::Contains("ZSTD"));
  }
  SECTION("a nested column") {
    auto fs = fields();
    io::flatbuffer::TableBuilder list;
    list.add_string(fmt::field::kName, "points")
        .add<uint8_t>(fmt::field::kTypeType, fmt::kList)
        .add_table(fmt::field::kType, io::flatbuffer::TableBuilder())
        .add_tables(fmt::field::kChildren, {arrow_detail::field(t.columns()[0])});
    fs.push_back(list);
    CHECK_THROWS_WITH(
        parse(arrow_detail::assemble_file(arrow_detail::schema(fs), {batch}), "map.feather"),
        Catch::Contains("map.feather") && Catch::Contains("column 'points'") && Catch::Contains("nested type List"));
  }
  SECTION("a dictionary-encoded column") {
    auto fs = fields();
    io::flatbuffer::TableBuilder dict;
    dict.add<int64_t>(0, 0);
    io::flatbuffer::TableBuilder f = arrow_detail::field(Column::strings("category", {}));
    f.add_table(fmt::field::kDictionary, dict);
    fs.push_back(f);
    CHECK_THROWS_WITH(
        parse(arrow_detail::assemble_file(arrow_detail::schema(fs), {batch}), "a.feather"),
        Catch::Contains("a.feather") && Catch::Contains("column 'category'") && Catch::Contains("dictionary-encoded"));
  }
  SECTION("another type") {
    auto fs = fields();
    io::flatbuffer::TableBuilder ts;
    ts.add_string(fmt::field::kName, "timestamp")
        .add<uint8_t>(fmt::field::kTypeType, fmt::kTimestamp)
        .add_table(fmt::field::kType, io::flatbuffer::TableBuilder().add<int16_t>(0, 2))
        .add_tables(fmt::field::kChildren, {});
    fs.insert(fs.begin(), ts);
    CHECK_THROWS_WITH(parse(arrow_detail::assemble_file(arrow_detail::schema(fs), {batch}), "b.feather"),
                      Catch::Contains("b.feather") && Catch::Contains("column 'timestamp'") &&
                          Catch::Contains("type Timestamp is not supported"));
  }
  SECTION("a batch that does not match the schema") {
    auto fs = fields();
    fs.pop_back();
    CHECK_THROWS_WITH(parse(arrow_detail::assemble_file(arrow_detail::schema(fs), {batch}), "c.feather"),
                      Catch::Contains("c.feather: record batch 0") && Catch::Contains("2 field nodes"));
  }
  SECTION("big-endian") {
    io::flatbuffer::TableBuilder s;
    s.add<int16_t>(fmt::schema::kEndianness, 1).add_tables(fmt::schema::kFields, fields());
    CHECK_THROWS_WITH(parse(arrow_detail::assemble_file(s, {batch}), "d.feather"),
                      Catch::Contains("d.feather") && Catch::Contains("big-endian"));
  }
  SECTION("Feather v1, an IPC stream, something else") {
    CHECK_THROWS_WITH(parse(std::string("FEA1") + std::string(40, '\0'), "v1.feather"),
                      Catch::Contains("v1.feather: a Feather v1 file"));
    CHECK_THROWS_WITH(parse(std::string(4, '\xff') + std::string(40, '\0'), "s.arrows"),
                      Catch::Contains("s.arrows: an Arrow IPC stream"));
    CHECK_THROWS_WITH(parse("{\"not\": \"arrow\"}", "x.json"), Catch::Contains("x.json: not an Arrow IPC file"));
    CHECK_THROWS_WITH(read_arrow_file("/nonexistent/intrinsics.feather"),
                      Catch::Contains("/nonexistent/intrinsics.feather: cannot read"));
  }
  SECTION("a row count beyond the buffers is refused before anything is allocated") {
    ArrowWriteSettings raw;
    raw.compression = ArrowCompression::kNone;
    Table one("one");
    one.add(Column::integers("timestamp_ns", ColumnType::kInt64, {1, 2}));
    auto b = arrow_detail::encode_batch(one, 0, 2, raw);
    const int64_t huge = int64_t{1} << 40;
    std::string nodes(16, '\0'), buffers(32, '\0');
    std::memcpy(&nodes[0], &huge, 8);
    const int64_t values_length = 16;
    std::memcpy(&buffers[24], &values_length, 8);
    b.header = io::flatbuffer::TableBuilder();
    b.header.add<int64_t>(0, huge).add_structs(1, nodes, 1, 8).add_structs(2, buffers, 2, 8);
    const std::string f =
        arrow_detail::assemble_file(arrow_detail::schema({arrow_detail::field(one.columns()[0])}), {b});
    CHECK_THROWS_WITH(parse(f, "poses.feather"),
                      Catch::Contains("poses.feather: record batch 0: column 'timestamp_ns' (int64)") &&
                          Catch::Contains("16 bytes for 1099511627776 rows"));
  }
  SECTION("one batch listed many times in the footer") {
    const std::string f = arrow_detail::assemble_file(arrow_detail::schema(fields()), {batch}, 10000);
    CHECK_THROWS_WITH(parse(f, "e.feather"),
                      Catch::Contains("e.feather: record batch 1") && Catch::Contains("overlap or are out of order"));
  }
  SECTION("a truncated file") {
    const std::string f = serialize_arrow_file(t);
    for (size_t n : {size_t{0}, size_t{7}, f.size() / 2, f.size() - 1}) {
      CHECK_THROWS_WITH(parse(f.substr(0, n), "cut.feather"), Catch::StartsWith("cut.feather: "));
    }
  }
}
