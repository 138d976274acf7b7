# glamr run: default pipeline config (docs/pipeline.md). Weights are the paper's / the authors'
# dynamic-camera defaults (../shared/notes/glamr-reference.md, Stage IV) except where marked.
# Every energy term is a mean over its elements; per-frame differences (ego dxy and dphi,
# camera and root smoothness) are multiplied by fps, so the weights are per second.
models:
  infiller: models/infiller.pt   # Stage II checkpoint (relative to the working directory)
  # infiller_coarse: models/infiller_coarse.pt   # optional: keyframes for long gaps from a coarse infiller (docs/infiller.md)
  trajpred: models/trajpred_pipeline.pt   # Stage III checkpoint trained on infilled input (models/trajpred.md)
coarse_min_gap: 60  # with models.infiller_coarse: gaps of at least this many frames get its keyframes
# infill_match:       # optional: the last `samples` Stage II samples are library motion (motion matching, docs/infiller.md)
#   motions: /tmp/glamr-motionlib   # a motion library folder (`glamr motion import`)
#   split: train
#   samples: 1
# trajectory_match:   # optional: Stage III's steps from library motion that moves like the body (docs/pipeline.md)
#   motions: /tmp/glamr-motionlib
#   split: train
#   weight: 1.0       # steps between visible frames; occluded_weight: the others (default: weight)
# (scenes/glamr-run-matched.yaml: both blocks, as measured)
samples: 1          # Stage II samples saved in pose_body_samples; sample 0 goes on to Stage IV
seed: 0
prior_mean: true    # the main result uses the priors' means
infill_sample: true   # Stage II sample 0 is a seeded prior sample; Stage III keeps its prior mean (ours; docs/pipeline.md)
use_trajpred: true  # false: the ablation "GLAMR w/o trajectory predictor" (static level camera, no E_reg)
trajpred_candidates: 1  # >1: also Stage III samples, each through Stage IV; the lowest energy wins
trajpred_speed_scales: [1.0]  # each candidate also with its steps scaled by these factors, each through Stage IV (docs/pipeline.md)
static_camera_start: false  # also start Stage IV from the level static camera (a diagnostic: the init or the energy?)
static_camera_candidate: true  # also run Stage IV with every camera held at the level static camera (ours; docs/pipeline.md)
static_camera_max_step_rms: 0.6  # m/s, [0, 10]: that run wins when its E_reg step residual on visible steps is at most this
static_camera_min_step_ratio: 2.0  # [0, 100]: ... and at least this many times the free-camera winner's
heading_from_estimates: true  # the authors' initialisation: heading from the estimates through a static camera (docs/pipeline.md)
fixed_travel_heading: false   # E_reg's steps in each body's own heading (ours); true: the initial heading path, the authors' (docs/pipeline.md)
background_cameras: true        # the camera's pan from the frames' background, one still camera in Stage IV where it holds (ours; docs/pipeline.md, "Cameras from the background")
background_camera_smooth: 1.0e+6  # that camera's rotation and centre smoothness (chosen on the val split)
cleanup:
  max_orientation_jump_rad: 1.0471975511965976   # pi/3: drop flipped camera-frame orientations
stage4:
  max_iterations: 50
  num_threads: 1
  linear_solver: sparse_normal_cholesky   # or sparse_schur, iterative_schur, dense_qr
  optimize_cameras: true
  optimize_focal: false   # true: one focal-length scale is optimised too (ours; for approximate intrinsics, docs/pipeline.md)
  focal_scale_min: 0.5    # its bounds (equal: a known scale)
  focal_scale_max: 4.0
  weights:
    kp2d: 1.0              # E_2D, Geman-McClure robust, pixels
    kp2d_sigma_px: 100.0
    kp2d_min_conf: 0.3     # keypoints below this confidence are dropped
    traj_orient: 1.0e+5    # E_traj camera-frame root orientation (rad^2)
    traj_trans: 1.0e+2     # E_traj camera-frame pelvis position (m^2); ours, the paper gives no value
    reg_dxy: 3.0e+2        # E_reg ego step
    reg_z: 1.0e+2          # E_reg root height
    reg_eta: 5.0e+3        # E_reg tilt (6D)
    reg_dphi: 3.0e+3       # E_reg heading change (only with heading_from_estimates: false)
    reg_dxy_visible_scale: 1.0   # reg_dxy times this between two visible frames; ours (docs/pipeline.md)
    root_smooth: 1.0e+2    # world root-orientation smoothness across occluded frames; ours (docs/pipeline.md)
    root_smooth_visible: 0.0   # the same between visible frames
    cam_rot_smooth: 3.0e+2     # E_cam rotation smoothness; ours (the paper's 1e1), chosen on the val split (docs/pipeline.md)
    cam_rot_smooth_unseen_scale: 1.0   # cam_rot_smooth times this on steps where nobody is seen on both frames; ours (docs/pipeline.md)
    cam_rot_accel: 0.0         # E_cam angular acceleration (ours; a steady pan is free), per (rad/s^2)^2
    cam_centre_smooth: 1.0e+4  # E_cam centre smoothness: the authors' Dynamic Human3.6M value (their dynamic-camera config: 1e3), chosen on the val split (docs/pipeline.md)
    cam_up: 1.0e+6             # E_cam up-vector term
    pen: 0.0               # E_pen sphere-proxy penetration, off by default as in the implementation
    pen_radius_m: 0.12
    focal_prior: 10.0      # w (log s)^2 on the focal scale s (with optimize_focal)
    scale_by_fps: true
