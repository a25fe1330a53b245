#include "flexmap/data/synthetic/synthetic_entry.h"

#include "flexmap/data/synthetic/synthetic_factory.h"

namespace flexmap::data::synthetic {

DatasetEntry dataset_entry() {
  DatasetEntry e;
  e.name = "synthetic";
  e.make = make_synthetic_dataset;
  return e;
}

}  // namespace flexmap::data::synthetic
