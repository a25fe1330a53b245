#pragma once
// What the ranks of a run agree on in each step (trainer.h), in one place: small float64
// all-reduces on the host, the same sequence on every rank.
//   before the loss (train.loss.normalization = batch only): the whole step's views and GT count,
//     which the loss divides by (losses.h StepCounts);
//   after the loss: the step's loss, terms and GT count (each rank's loss and terms weighted by
//     its share of the step's views), whether any rank's loss is non-finite (then every rank skips
//     the step) and whether any rank was asked to stop (then every rank stops after the step).
// With the local communicator (one process) every sum is the rank's own value: the record is left
// as it is (share 1) and the stop request is this process's.
#include <cstdint>

#include "flexmap/distributed/communicator.h"
#include "flexmap/training/batch_loader.h"
#include "flexmap/training/losses.h"
#include "flexmap/training/trainer.h"

namespace flexmap::training {

// The whole step's views and GT count (batch: this rank's share of step `step`, 1-based).
StepCounts agree_on_counts(dist::Communicator& comm, const TrainBatch& batch, int64_t step);

// Makes r.loss (NaN when any rank's is non-finite), r.terms and r.num_gt those of the whole step;
// `share` weights this rank's loss and terms, `finite` says whether its loss is finite. Returns the
// stop signal agreed (0: go on; core/stop_signal.h).
int agree_on_step(dist::Communicator& comm, StepRecord& r, double share, bool finite);

}  // namespace flexmap::training
