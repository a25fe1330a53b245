#pragma once
// The ego's path through a scene: it drives along the main road (roads[0]) in one of the right-hand
// lanes at a constant speed, with a slow lateral wobble inside the lane; the heading follows the
// path. The ego reference point stays on the ground (z = 0), so ego -> global is planar (x, y, yaw).
#include <cstdint>

#include "flexmap/core/random.h"
#include "flexmap/data/synthetic/road_network.h"
#include "flexmap/data/synthetic/synthetic_options.h"
#include "flexmap/geometry/transform.h"

namespace flexmap::data::synthetic {

struct Trajectory {
  double s_start = 60.0;       // arc length on the main road at time 0, m
  double speed = 8.0;          // m/s
  double lane_offset = -1.75;  // lane centre, m (+ left of the main road's centre line)
  double wobble = 0.2;         // lateral wobble amplitude, m
  double wavelength = 80.0;    // of the wobble, m
  double phase = 0.0;          // rad
};

// Main road length a scene needs: 60 m behind the first frame, the drive, 90 m ahead of the last.
double required_road_length(const SyntheticOptions& options);

Trajectory draw_trajectory(const Road& main, const SyntheticOptions& options, Rng& rng);

// ego -> global at `time` s after the scene's first frame.
geometry::Rigid3 ego_pose(const Road& main, const Trajectory& trajectory, double time);

}  // namespace flexmap::data::synthetic
