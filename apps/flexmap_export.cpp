// flexmap_export: Export a trained FlexMap model as TorchScript.
#include "flexmap/core/app.h"

int main(int argc, char** argv) {
  const flexmap::AppSpec spec{
      "flexmap_export",
      "Export a trained FlexMap model as TorchScript.",
      /*uses_config=*/true,
      {{"checkpoint", "FILE", "model checkpoint to export", false},
       {"output", "FILE", "output file (default: export.output in the work dir)", false}}};
  return flexmap::run_app(spec, argc, argv, [](flexmap::AppContext&) -> int {
    flexmap::not_available_yet("flexmap_export", "TorchScript export");
  });
}
