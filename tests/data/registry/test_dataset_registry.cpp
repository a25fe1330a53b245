#include <string>
#include <vector>

#include "flexmap/core/error.h"
#include "flexmap/data/registry/dataset_factory.h"
#include "flexmap/data/registry/dataset_registry.h"
#include "support/catch.h"

using namespace flexmap::data;

TEST_CASE("the registry names every dataset once, with what flexmap_prepare needs of the real ones",
          "[data][registry]") {
  CHECK(dataset_names() == std::vector<std::string>{"synthetic", "nuscenes", "av2"});
  for (const DatasetEntry& e : dataset_registry()) {
    INFO(e.name);
    CHECK(find_dataset(e.name) == &e);
    CHECK(e.make);
    // Prepared datasets come with their image paths, cache folder and val split; the synthetic
    // world is made on the fly.
    CHECK(static_cast<bool>(e.prepare) == (e.name != "synthetic"));
    CHECK(static_cast<bool>(e.image_path) == static_cast<bool>(e.prepare));
    CHECK(static_cast<bool>(e.cache_folder) == static_cast<bool>(e.prepare));
    CHECK(static_cast<bool>(e.val_split) == static_cast<bool>(e.prepare));
  }
  DataOptions options;
  options.nuscenes().cache_dir("/tmp/cache_n").val_split("mini_val");
  CHECK(find_dataset("nuscenes")->cache_folder(options) == "/tmp/cache_n");
  CHECK(find_dataset("nuscenes")->val_split(options) == "mini_val");
  options.av2().root("/data/av2");
  CHECK(find_dataset("av2")->cache_folder(options) == options.av2().cache_folder());
  CHECK(find_dataset("kitti") == nullptr);
}

TEST_CASE("the factory makes the registry's datasets and names the registered ones otherwise", "[data][registry]") {
  DataOptions options;
  options.synthetic().num_train_samples(8).num_val_samples(4).frames_per_scene(4);
  const auto val = make_dataset(options, Split::kVal);
  REQUIRE(val);
  CHECK(val->size() == 4);
  options.dataset("kitti");
  try {
    make_dataset(options, Split::kVal);
    FAIL("no error");
  } catch (const flexmap::Error& e) {
    CHECK(e.exit_code() == 2);
    CHECK_THAT(e.what(), Catch::Contains("data.dataset: no reader for 'kitti' (registered: synthetic, nuscenes, av2)"));
  }
}
