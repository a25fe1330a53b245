#include "flexmap/evaluation/average_precision.h"
#include "support/catch.h"

using namespace flexmap::evaluation;

TEST_CASE("AP of a known PR curve (mmdet 'area' mode)", "[evaluation][ap]") {
  // TP, FP, TP, FP, FP with 4 GT: recall .25 .25 .5 .5 .5, precision 1 .5 .667 .5 .4; the envelope
  // gives 0.25 * 1 + 0.25 * 2/3 (recall never reaches beyond 0.5).
  const ApResult r = average_precision({1, 0, 1, 0, 0}, 4);
  REQUIRE(r.ap);
  CHECK(*r.ap == Approx(0.25 + 0.25 * 2.0 / 3.0).margin(1e-12));
  CHECK(*r.recall == Approx(0.5));
  CHECK(r.num_tp == 2);
  CHECK(r.num_dets == 5);
  CHECK(area_under_envelope({0.5, 1.0}, {1.0, 0.5}) == Approx(0.75).margin(1e-12));
  CHECK(area_under_envelope({}, {}) == 0.0);
}

TEST_CASE("AP edge cases: perfect, all FP, no GT, no detections", "[evaluation][ap]") {
  CHECK(*average_precision({1, 1, 1}, 3).ap == Approx(1.0));
  CHECK(*average_precision({0, 0}, 3).ap == 0.0);
  CHECK(*average_precision({}, 3).ap == 0.0);
  CHECK(*average_precision({}, 3).recall == 0.0);
  CHECK_FALSE(average_precision({0, 0}, 0).ap.has_value());
  CHECK_FALSE(average_precision({0, 0}, 0).recall.has_value());
  // An FP ranked first halves the precision of the one TP: 0.5.
  CHECK(*average_precision({0, 1}, 1).ap == Approx(0.5));
}

TEST_CASE("order_by_score is descending and stable on ties", "[evaluation][ap]") {
  const auto idx = order_by_score({0.2, 0.9, 0.5, 0.9, 0.1});
  CHECK(idx == std::vector<size_t>{1, 3, 2, 0, 4});
}
