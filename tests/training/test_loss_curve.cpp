#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "flexmap/core/error.h"
#include "flexmap/training/loss_curve.h"
#include "support/catch.h"
#include "support/fixtures.h"

using namespace flexmap::training;

TEST_CASE("loss curve PNG from a training log, resumed steps replaced", "[training][loss_curve]") {
  const std::string dir = flexmap::testing::temp_dir("loss_curve");
  {
    std::ofstream log(dir + "/train_log.jsonl");
    for (int s = 1; s <= 5; ++s) {
      log << "{\"step\": " << s << ", \"loss\": " << 10.0 / s << ", \"terms\": {\"cls\": " << 1.0 / s
          << ", \"d0.cls\": 2.0}, \"skipped\": false}\n";
    }
    log << "{\"step\": 4, \"loss\": 9.0, \"skipped\": false}\n";  // resumed after a checkpoint at step 3
    log << "{\"step\": 5, \"loss\": null, \"skipped\": true}\n";
  }
  const auto points = read_loss_log(dir + "/train_log.jsonl", [](const std::string& name) { return name == "cls"; });
  REQUIRE(points.size() == 4);
  CHECK(points[1].terms == std::map<std::string, double>{{"cls", 0.5}});
  CHECK(points.back().terms.empty());  // the resumed line has no terms
  CHECK(read_loss_log(dir + "/train_log.jsonl")[0].terms.empty());
  CHECK(points.back().step == 4);
  CHECK(points.back().loss == Approx(9.0));
  write_loss_curve(dir + "/curve.png", points, "test", 2);
  const auto img = cv::imread(dir + "/curve.png");
  CHECK(img.cols == 900);
  CHECK(img.rows == 500);
  CHECK_THROWS_AS(write_loss_curve(dir + "/none.png", {}, "empty"), flexmap::Error);
  CHECK_THROWS_AS(read_loss_log(dir + "/missing.jsonl"), flexmap::Error);
}
