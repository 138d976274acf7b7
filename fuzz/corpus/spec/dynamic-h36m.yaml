# Dynamic Human3.6M (GLAMR, CVPR 2022): a static camera, each frame cropped by a 300 x 600
# window whose centre swings 200 px around the person with a period of 120 frames, so the
# person leaves the view for long stretches. No objects, no missed detections.
frames: 300
fps: 30
seed: 2022
sequences: 4
people:
  - motion: auto          # the --mocap library when given, else the committed real clips (scenes/motion)
    split: test
    start: [0, 0]
    area_radius_m: 2.5     # motion: procedural walks stay inside a capture area of 5 m across
    heading_deg: 90
    start_jitter_m: 0.5
    heading_jitter_deg: 180
camera:
  type: static
  width: 1000
  height: 1000
  focal_px: 1150
  position: [5.5, 0, 1.6]
  look_at: [0, 0, 0.9]
crop:
  width: 300
  height: 600
  magnitude_px: 200
  period_frames: 120
  axis: x
  assumed_intrinsics: approximate   # f = 600, principal point at the crop centre, as in the paper
visibility:
  min_bbox_fraction: 0.8
  min_joints_inside: 15
ground: checker
