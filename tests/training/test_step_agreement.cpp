#include <cmath>
#include <vector>

#include "flexmap/training/step_agreement.h"
#include "support/catch.h"
#include "support/dist_test_support.h"

using namespace flexmap;
using namespace flexmap::training;

namespace {

// A batch of `views` views with `gt` elements each (only the counts matter here).
TrainBatch batch_of(int64_t views, int64_t gt) {
  TrainBatch b;
  for (int64_t v = 0; v < views; ++v) {
    ViewTargets t;
    t.labels = torch::zeros({gt}, torch::kInt64);
    b.targets.push_back(t);
  }
  return b;
}

StepRecord record(double loss, int64_t num_gt) {
  StepRecord r;
  r.step = 7;
  r.loss = loss;
  r.num_gt = num_gt;
  r.terms = {{"cls", loss / 2}, {"pts", loss / 4}};
  return r;
}

}  // namespace

TEST_CASE("step agreement: one process keeps its own record", "[training][step_agreement]") {
  const auto comm = dist::Communicator::local();
  const auto counts = agree_on_counts(*comm, batch_of(3, 5), 7);
  CHECK(counts.views == 3);
  CHECK(counts.num_gt == 15);
  auto r = record(2.5, 15);
  CHECK(agree_on_step(*comm, r, 1.0, true) == 0);
  CHECK(r.loss == 2.5);  // exactly: a sum over one rank
  CHECK(r.terms.at("cls") == 1.25);
  CHECK(r.num_gt == 15);
  auto skipped = record(2.5, 15);
  agree_on_step(*comm, skipped, 1.0, false);
  CHECK(std::isnan(skipped.loss));
}

TEST_CASE("step agreement: ranks agree on counts, share-weighted losses and non-finite steps",
          "[training][step_agreement]") {
  // What each rank got; checked on the test's own thread after the ranks end (Catch2's assertions
  // are not thread-safe).
  struct Got {
    StepCounts counts;
    StepRecord finite, nonfinite;
    int stop = -1;
  };
  std::vector<Got> got(2);
  flexmap::testing::run_ranks(2, [&](int rank, dist::Communicator& comm) {
    Got& g = got[static_cast<size_t>(rank)];
    // Rank 0 holds 1 of the step's 4 views (2 GT each), rank 1 the other 3 (1 GT each).
    g.counts = agree_on_counts(comm, rank == 0 ? batch_of(1, 2) : batch_of(3, 1), 7);
    const double share = rank == 0 ? 0.25 : 0.75;
    g.finite = record(rank == 0 ? 4.0 : 8.0, rank == 0 ? 2 : 3);
    g.stop = agree_on_step(comm, g.finite, share, true);
    // One rank's non-finite loss: every rank skips the step.
    g.nonfinite = record(rank == 0 ? 4.0 : NAN, 1);
    agree_on_step(comm, g.nonfinite, share, rank == 0);
  });
  for (const Got& g : got) {
    CHECK(g.counts.views == 4);
    CHECK(g.counts.num_gt == 5);
    CHECK(g.stop == 0);
    CHECK(g.finite.loss == Approx(0.25 * 4.0 + 0.75 * 8.0).epsilon(1e-15));
    CHECK(g.finite.terms.at("cls") == Approx(0.25 * 2.0 + 0.75 * 4.0).epsilon(1e-15));
    CHECK(g.finite.terms.at("pts") == Approx(0.25 * 1.0 + 0.75 * 2.0).epsilon(1e-15));
    CHECK(g.finite.num_gt == 5);
    CHECK(std::isnan(g.nonfinite.loss));
    CHECK(g.nonfinite.num_gt == 2);
  }
}
