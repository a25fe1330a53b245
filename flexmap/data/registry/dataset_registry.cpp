#include "flexmap/data/registry/dataset_registry.h"

#include "flexmap/data/av2/av2_entry.h"
#include "flexmap/data/nuscenes/nuscenes_entry.h"
#include "flexmap/data/synthetic/synthetic_entry.h"

namespace flexmap::data {

const std::vector<DatasetEntry>& dataset_registry() {
  static const std::vector<DatasetEntry> entries = {synthetic::dataset_entry(), nuscenes::dataset_entry(),
                                                    av2::dataset_entry()};
  return entries;
}

const DatasetEntry* find_dataset(const std::string& name) {
  for (const DatasetEntry& e : dataset_registry()) {
    if (e.name == name) return &e;
  }
  return nullptr;
}

std::vector<std::string> dataset_names() {
  std::vector<std::string> names;
  for (const DatasetEntry& e : dataset_registry()) names.push_back(e.name);
  return names;
}

}  // namespace flexmap::data
