# The built-in synthetic driving world (generated on the fly, no files needed; docs/synthetic_world.md).
_base_: ../cameras/nuscenes.yaml
data:
  dataset: synthetic
  image_size: [112, 196]
  gt:
    bev_range: [-30.0, -30.0, 30.0, 30.0]
    patch_size: 120.0
    num_points: 20
    eval_num_points: 100
    min_piece_length: 1.0
  synthetic:
    seed: 0                    # the world is a pure function of (seed, split, index)
    num_train_samples: 8000
    num_val_samples: 400
    frames_per_scene: 40       # consecutive indices = consecutive frames (temporal context)
    frame_interval: 0.5        # s (nuScenes key frames, 2 Hz)
    speed: [3.0, 12.0]         # m/s
    rig: nuscenes6             # nuscenes6 | av2_7 | custom (then list `cameras`)
    height_jitter: 0.05        # per-scene camera height change, +- m
    pitch_jitter_deg: 1.0      # per-scene camera pitch change, +- deg
    render_distance: 70.0      # m; farther ground is fog
    texel_size: 0.0            # ground texture m / texel; 0 = from the image width
    world:
      min_lanes: 1             # lanes per direction
      max_lanes: 4
      lane_width: [3.0, 3.8]
      curve_probability: 0.4
      curve_radius: [40.0, 250.0]
      intersection_probability: 0.5
      t_junction_probability: 0.3
      crossing_probability: 0.7
      midblock_crossing_probability: 0.2
      dashed_probability: 0.8
      sidewalk_width: 3.0
    photometric:
      brightness: 0.25
      contrast: 0.2
      color_temperature: 0.08
      noise_std: 0.03
      paint_wear: 0.35
