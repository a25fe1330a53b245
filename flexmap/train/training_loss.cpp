#include "flexmap/train/training_loss.h"

#include "flexmap/core/error.h"
#include "flexmap/train/class_ce_loss.h"

namespace flexmap::train {

StepLoss training_loss(const model::FlexMapOutput& out, const TrainBatch& batch, const ExperimentOptions& options) {
  const auto& lo = options.train().loss();
  StepLoss r;
  r.terms = compute_loss(out.logits, out.points, batch.targets, batch.contexts, lo, options.data().gt().bev_range());
  if (lo.pv_seg_weight() > 0) {
    if (!out.pv_seg.defined() || !batch.pv_seg.defined()) {
      throw runtime_error("training", "train.loss.pv_seg_weight > 0 but the model output or the batch has no pv_seg");
    }
    const auto seg = pv_seg_loss(out.pv_seg, batch.pv_seg.to(out.pv_seg.device()), lo.pv_seg_pos_weight());
    r.pv_seg = seg.item<double>();
    r.terms.total = r.terms.total + lo.pv_seg_weight() * seg;
  }
  if (lo.class_ce_weight() > 0) {
    const auto ce = class_ce_loss(out.logits, r.terms.matched);
    r.class_ce = ce.item<double>();
    r.terms.total = r.terms.total + lo.class_ce_weight() * ce;
  }
  return r;
}

LoaderOptions loader_options(const ExperimentOptions& options, const model::FlexMapImpl& model) {
  LoaderOptions lo;
  lo.num_points = options.data().gt().num_points();
  lo.bev_range = options.data().gt().bev_range();
  if (options.train().loss().pv_seg_weight() > 0) {
    const auto& size = options.data().image_size();
    lo.pv_seg_size = model.fusion->output_size(size[0], size[1]);
    lo.pv_seg_classes = options.model().aux_seg().num_classes();
    lo.pv_seg_thickness = static_cast<int>(options.train().loss().pv_seg_thickness());
  }
  return lo;
}

}  // namespace flexmap::train
