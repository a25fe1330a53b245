#pragma once
// How ranks split a list of n items (a step's sequences, the validation samples): contiguous and
// balanced, rank r gets [begin, end), the first n % W ranks one item more than the others.
#include <cstdint>
#include <utility>

namespace flexmap::dist {

inline std::pair<int64_t, int64_t> shard_range(int64_t n, int rank, int world_size) {
  const int64_t w = world_size, r = rank, base = n / w, extra = n % w;
  const int64_t begin = r * base + (r < extra ? r : extra);
  return {begin, begin + base + (r < extra ? 1 : 0)};
}

}  // namespace flexmap::dist
