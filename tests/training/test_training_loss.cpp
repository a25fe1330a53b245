#include "flexmap/training/training_loss.h"
#include "support/catch.h"

using flexmap::training::is_headline_term;

TEST_CASE("headline terms: the last layer's and the auxiliary ones, not d<l>.*", "[training][loss]") {
  for (const char* name : {"cls", "pts", "dir", "pv_seg", "class_ce", "depth.x", "d.cls", "dx.cls"}) {
    INFO(name);
    CHECK(is_headline_term(name));
  }
  for (const char* name : {"d0.cls", "d1.pts", "d12.dir"}) {
    INFO(name);
    CHECK_FALSE(is_headline_term(name));
  }
}
