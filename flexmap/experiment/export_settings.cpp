#include "flexmap/experiment/export_settings.h"

namespace flexmap::experiment {

deploy::ExportSettings export_settings(const ExperimentOptions& options) {
  deploy::ExportSettings s;
  s.height = options.data().image_size()[0];
  s.width = options.data().image_size()[1];
  s.top_k = options.eval().top_k();
  s.bev_range = options.data().gt().bev_range();
  s.classes = options.eval().classes();
  s.bf16 = options.export_options().bf16();
  return s;
}

}  // namespace flexmap::experiment
