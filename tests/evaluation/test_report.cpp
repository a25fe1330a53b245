#include <filesystem>
#include <fstream>
#include <sstream>

#include "flexmap/evaluation/report.h"
#include "support/catch.h"
#include "support/fixtures.h"

using namespace flexmap;
using namespace flexmap::evaluation;

namespace {

// Two classes, two thresholds; class 1 has no GT (nulls); stream F only.
EvalResult sample_result() {
  EvalResult r;
  r.classes = {"divider", "boundary"};
  r.thresholds = {0.5, 1.0};
  ConfigMetrics m;
  m.name = "front";
  m.streams = {"F"};
  m.num_samples = 4;
  ClassMetrics a{10, 12, {0.25, 0.75}, {0.5, 0.9}};
  ClassMetrics b{0, 3, {std::nullopt, std::nullopt}, {std::nullopt, std::nullopt}};
  m.overall = {a, b};
  m.per_view["F"] = m.overall;
  m.map = mean_ap(m.overall);
  m.miou = miou_from_counts({5, 0}, {10, 0});
  r.configs.push_back(m);
  r.warnings = {"3 point(s) clamped"};
  return r;
}

}  // namespace

TEST_CASE("threshold keys", "[evaluation][report]") {
  CHECK(threshold_key(0.5) == "0.5");
  CHECK(threshold_key(1.0) == "1.0");
  CHECK(threshold_key(1.5) == "1.5");
  CHECK(threshold_key(2) == "2.0");
  CHECK(threshold_key(1.25) == "1.25");
}

TEST_CASE("metrics.json has the docs/design.md 4.1 shape with nulls where undefined", "[evaluation][report]") {
  const EvalResult r = sample_result();
  const auto j = config_metrics_json(r.configs[0], r);
  CHECK(j["mAP"].get<double>() == Approx(0.5));
  CHECK(j["ap"]["divider"]["0.5"].get<double>() == Approx(0.25));
  CHECK(j["ap"]["divider"]["1.0"].get<double>() == Approx(0.75));
  CHECK(j["ap"]["boundary"]["0.5"].is_null());
  CHECK(j["per_view"]["F"]["divider"]["1.0"].get<double>() == Approx(0.75));
  CHECK(j["num_gt"]["divider"] == 10);
  CHECK(j["num_dets"]["boundary"] == 3);
  CHECK(j["miou"]["divider"].get<double>() == Approx(0.5));
  CHECK(j["miou"]["boundary"].is_null());
  CHECK(j["miou"]["mean"].get<double>() == Approx(0.5));
  CHECK(j["recall"]["divider"]["1.0"].get<double>() == Approx(0.9));
  const auto all = metrics_json(r, {{"thresholds", "0.5, 1.0 m"}});
  CHECK(all["settings"]["thresholds"] == "0.5, 1.0 m");
  CHECK(all["configs"]["front"] == j);
  CHECK(all["warnings"][0] == "3 point(s) clamped");
}

TEST_CASE("the table lists classes x thresholds under the settings", "[evaluation][report]") {
  const EvalResult r = sample_result();
  const std::string text = format_report(r, {{"thresholds", "0.5, 1.0 m"}});
  CHECK_THAT(text, Catch::StartsWith("thresholds: 0.5, 1.0 m\n"));
  CHECK_THAT(text, Catch::Contains("config front (F), 4 samples"));
  CHECK_THAT(text, Catch::Contains("divider       1.0   10     12       90.00   75.00"));
  CHECK_THAT(text, Catch::Contains("boundary      0.5    0      3           -       -"));
  CHECK_THAT(text, Catch::Contains("mAP 50.00"));
  CHECK_THAT(text, Catch::Contains("mIoU 50.00 (divider 50.00, boundary -)"));
  CHECK_THAT(text, Catch::Contains("warning: 3 point(s) clamped"));
  const std::string md = metrics_markdown(r, {{"thresholds", "0.5, 1.0 m"}});
  CHECK_THAT(md, Catch::Contains("- thresholds: 0.5, 1.0 m"));
  CHECK_THAT(md, Catch::Contains("| divider | 0.5 | 10 | 12 | 50.00 | 25.00 |"));
  const std::string dir = testing::temp_dir("report");
  write_reports(dir, r, {});
  CHECK(std::filesystem::exists(dir + "/metrics.json"));
  CHECK(std::filesystem::exists(dir + "/metrics.md"));
  std::ifstream in(dir + "/front/metrics.json");
  std::stringstream ss;
  ss << in.rdbuf();
  CHECK(nlohmann::json::parse(ss.str()) == config_metrics_json(r.configs[0], r));
}
