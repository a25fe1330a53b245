#pragma once
// The purposes of the synthetic world's random streams: each (seed, split, scene[, frame]) draws
// one stream per purpose (core/random.h mixes the purpose into the seed).
#include <cstdint>

namespace flexmap::data::synthetic {

enum class Stream : uint64_t { kWorld = 1, kTrajectory, kRig, kLook, kFrame, kNoise };

}  // namespace flexmap::data::synthetic
