// flexmap_train: Train FlexMap (multi-config dynamic batching, checkpoints, --resume).
#include "flexmap/core/app.h"

int main(int argc, char** argv) {
  const flexmap::AppSpec spec{
      "flexmap_train",
      "Train FlexMap (multi-config dynamic batching, checkpoints, --resume).",
      /*uses_config=*/true,
      {{"resume", "", "continue from the latest checkpoint in the work dir", false},
       {"load-from", "FILE", "initialise the weights from a checkpoint (weights only)", false}}};
  return flexmap::run_app(spec, argc, argv, [](flexmap::AppContext&) -> int {
    flexmap::not_available_yet("flexmap_train", "training, issue 7");
  });
}
