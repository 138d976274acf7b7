# A hand-held camera follows a walker past boxes, a pillar and a moving wall segment, with
# missed detections on top of the occlusions and the oscillating crop.
frames: 300
fps: 30
seed: 7
sequences: 4
people:
  - motion: auto
    gait: walk
    start: [0.5, 0]
    area_radius_m: 2.5
    heading_deg: 0
    start_jitter_m: 0.3
    heading_jitter_deg: 20
camera:
  type: handheld
  width: 1000
  height: 1000
  focal_px: 1000
  position: [1.0, -6.0, 1.5]
  look_at: [1.0, 0, 0.9]
  shake_deg: 1.5
  shake_m: 0.03
crop:
  width: 400
  height: 600
  magnitude_px: 150
  period_frames: 150
occluders:
  - type: box
    size: [0.8, 0.6, 1.1]
    position: [0.5, -1.2]
    color: [0.62, 0.42, 0.25]
  - type: pillar
    radius_m: 0.25
    height_m: 2.4
    position: [2.5, -1.5]
    color: [0.7, 0.7, 0.72]
  - type: wall
    size: [1.2, 0.12, 2.0]
    position: [-1.0, -1.8]
    path: [[-1.5, -1.8], [3.5, -1.8]]
    speed_mps: 0.6
    color: [0.35, 0.5, 0.65]
detections:
  miss_rate: 0.02
  burst_min: 5
  burst_max: 25
ground: grid
output:
  masks: true            # instance masks (docs/dataset-format.md): the SfM baselines hide the people with them
