// flexmap_eval: Evaluate a checkpoint or prediction files: per-view Chamfer AP and scene-level mIoU.
#include "flexmap/core/app.h"

int main(int argc, char** argv) {
  flexmap::AppSpec spec{"flexmap_eval",
                        "Evaluate a checkpoint or prediction files: per-view Chamfer AP and scene-level mIoU.",
                        /*uses_config=*/true, {}};
  spec.options = {{"checkpoint", "FILE", "model checkpoint to run", false},
                  {"predictions", "FILE", "predictions JSON (DESIGN.md 4.1) to score", false},
                  {"ground-truth", "FILE", "ground-truth JSON to score against", false},
                  {"configs", "LIST", "camera configurations to evaluate, comma separated", false},
                  {"vis", "N", "write pictures for the first N samples", false}};
  return flexmap::run_unavailable_app(spec, argc, argv, "evaluation, issue 6");
}
