#include "flexmap/training/training_loss.h"

#include "flexmap/core/error.h"
#include "flexmap/training/class_ce_loss.h"

namespace flexmap::training {

bool is_headline_term(const std::string& name) {
  // Earlier decoder layers' terms are "d<digits>.<term>".
  const size_t dot = name.find('.');
  if (name.empty() || name[0] != 'd' || dot == std::string::npos || dot < 2) return true;
  for (size_t i = 1; i < dot; ++i) {
    if (name[i] < '0' || name[i] > '9') return true;
  }
  return false;
}

StepLoss training_loss(const model::FlexMapOutput& out, const TrainBatch& batch, const TrainerOptions& options,
                       const StepCounts* step_counts) {
  const auto& lo = options.train.loss();
  const auto objective = compute_loss(out.logits, out.points, batch.targets, batch.contexts, lo,
                                      options.data.gt().bev_range(), step_counts);
  StepLoss r;
  r.total = objective.total;
  r.num_gt = objective.num_gt;
  const size_t layers = objective.cls.size();
  for (size_t l = 0; l < layers; ++l) {
    const std::string prefix = l + 1 == layers ? "" : "d" + std::to_string(l) + ".";
    r.terms[prefix + "cls"] = objective.cls[l];
    r.terms[prefix + "pts"] = objective.pts[l];
    r.terms[prefix + "dir"] = objective.dir[l];
  }
  if (lo.pv_seg_weight() > 0) {
    if (!out.pv_seg.defined() || !batch.pv_seg.defined()) {
      throw runtime_error("training", "train.loss.pv_seg_weight > 0 but the model output or the batch has no pv_seg");
    }
    const auto seg = pv_seg_loss(out.pv_seg, batch.pv_seg.to(out.pv_seg.device()), lo.pv_seg_pos_weight());
    r.terms["pv_seg"] = seg.item<double>();
    r.total = r.total + lo.pv_seg_weight() * seg;
  }
  if (lo.class_ce_weight() > 0) {
    const auto ce = class_ce_loss(out.logits, objective.matched);
    r.terms["class_ce"] = ce.item<double>();
    r.total = r.total + lo.class_ce_weight() * ce;
  }
  return r;
}

LoaderSettings loader_options(const TrainerOptions& options, const model::FlexMapImpl& model) {
  LoaderSettings lo;
  lo.num_points = options.data.gt().num_points();
  lo.bev_range = options.data.gt().bev_range();
  if (options.train.loss().pv_seg_weight() > 0) {
    const auto& size = options.data.image_size();
    lo.pv_seg_size = model.fusion->output_size(size[0], size[1]);
    lo.pv_seg_classes = options.model.aux_seg().num_classes();
    lo.pv_seg_thickness = static_cast<int>(options.train.loss().pv_seg_thickness());
  }
  return lo;
}

}  // namespace flexmap::training
