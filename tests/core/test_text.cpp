#include <string>
#include <vector>

#include "flexmap/core/text.h"
#include "support/catch.h"

using strings = std::vector<std::string>;

TEST_CASE("first_line keeps the text before the first newline", "[core][text]") {
  CHECK(flexmap::first_line("one\ntwo\nthree") == "one");
  CHECK(flexmap::first_line("alone") == "alone");
  CHECK(flexmap::first_line("\nafter") == "");
  CHECK(flexmap::first_line("") == "");
}

TEST_CASE("join and split_list are inverses on non-empty items", "[core][text]") {
  CHECK(flexmap::join({"a", "b", "c"}) == "a, b, c");
  CHECK(flexmap::join({"a", "b"}, ",") == "a,b");
  CHECK(flexmap::join({}) == "");
  CHECK(flexmap::join({"x"}) == "x");
  CHECK(flexmap::split_list("a,b,c") == strings{"a", "b", "c"});
  CHECK(flexmap::split_list(",a,,b,") == strings{"a", "b"});
  CHECK(flexmap::split_list("") == strings{});
  CHECK(flexmap::split_list(",,,") == strings{});
  CHECK(flexmap::split_list("a b;c", ';') == strings{"a b", "c"});
  const strings items{"front", "all6", "back"};
  CHECK(flexmap::split_list(flexmap::join(items, ",")) == items);
}
