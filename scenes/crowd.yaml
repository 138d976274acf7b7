# Three people crossing in front of an orbiting camera and occluding each other.
frames: 300
fps: 30
seed: 11
sequences: 4
people:
  - motion: auto
    start: [-0.8, 0.0]
    area_radius_m: 1.8
    heading_deg: 0
    start_jitter_m: 0.3
  - motion: auto
    gait: jog
    start: [0.8, 0.6]
    area_radius_m: 1.8
    heading_deg: 180
    start_jitter_m: 0.3
    betas: [1.0, 0.5]
  - motion: auto
    start: [0.0, -0.8]
    area_radius_m: 1.8
    heading_deg: 90
    start_jitter_m: 0.3
    betas: [-1.0, -0.5]
camera:
  type: orbit
  width: 1000
  height: 1000
  focal_px: 900
  position: [0, -7.0, 1.8]
  look_at: [0, 0, 0.9]
  orbit_deg_s: 6
crop:
  width: 500
  height: 600
  magnitude_px: 120
  period_frames: 200
detections:
  miss_rate: 0.01
  burst_min: 3
  burst_max: 15
ground: checker
output:
  masks: true            # instance masks (docs/dataset-format.md): the SfM baselines hide the people with them
