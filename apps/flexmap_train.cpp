// flexmap_train: Train FlexMap (multi-config dynamic batching, checkpoints, --resume).
#include "flexmap/core/app.h"

int main(int argc, char** argv) {
  flexmap::AppSpec spec{"flexmap_train",
                        "Train FlexMap (multi-config dynamic batching, checkpoints, --resume).",
                        /*uses_config=*/true, {}};
  spec.options = {{"resume", "", "continue from the latest checkpoint in the work dir", false},
                  {"load-from", "FILE", "initialise the weights from a checkpoint (weights only)", false}};
  return flexmap::run_unavailable_app(spec, argc, argv, "training, issue 7");
}
