# LVI-SAM dataset, CLIC: the VLP-16, the IMU and the fisheye camera.
# rosrun clic clic_offline --config config/lvi/clic.yaml --bag BAG --out DIR

# --- IMU: Microstrain 3DM-GX5, z down; noise densities of the paper's configs -----------------
imu:
  topic: /imu_raw
  rate_hz: 500
  gyro_noise: 1.0e-3
  gyro_walk: 2.0e-6
  accel_noise: 8.0e-3
  accel_walk: 5.0e-5
  gravity: 9.81
  time_offset: 0.0           # t_I (s): a sample stamped t was measured at t + t_I on the LiDAR clock
  max_gyro: 34.9             # full scale (rad/s; 2000 deg/s): samples at or beyond it are saturated, dropped
  max_accel: 156.9           # ... (m/s^2; 16 g)
  adaptive_noise: true       # the IMU factors' noise from their residuals: what the spline cannot follow
  adaptive_noise_memory_s: 1.0  # ... averaged over this much data (s)
  max_noise_scale: 50.0      # ... at most this times the white noise above

# --- LiDARs ------------------------------------------------------------------------------------
lidars:
  - topic: /points_raw                # Velodyne VLP-16
    stamp: scan_start        # the LVI-SAM bags stamp a scan at its start; 'time' is s after it
    scan_period: 0.1
    # LVI-SAM's extrinsicRot diag(-1, 1, -1) relates the axes; no translation
    T_imu_lidar: [-1, 0, 0, 0,  0, 1, 0, 0,  0, 0, -1, 0,  0, 0, 0, 1]

# --- camera: fisheye in the MEI unified model, JPEG (DATASETS.md, LVI-SAM's params_camera.yaml) --
camera:
  topic: /camera/image_raw/compressed  # sensor_msgs/CompressedImage (JPEG)
  frame_id: camera
  model: mei                 # [xi k1 k2 p1 p2 gamma1 gamma2 u0 v0]
  width: 720
  height: 540
  intrinsics: [1.9926618269451453, -0.0399258932468764, 0.15160828121223818, 0.00017756967825777937,
               -0.0011531239076798612, 669.8940458885896, 669.1450614220616, 377.9459252967363,
               279.63655686698144]
  # camera in the IMU frame (camera -> IMU), row-major 4x4 (LVI-SAM: extrinsicRotation / Translation)
  T_imu_cam: [0, 0, -1, 0.006422381632411965,
              -1, 0, 0, 0.019939800449065116,
              0, 1, 0, 0.03364235163589248,
              0, 0, 0, 1]
  frontend_thread: true      # track (and decode) images on a thread of their own (same results as in line)
  lookahead_s: 0.1           # a window is solved once images this far past its end are in: the thread tracks
                             # the next ones meanwhile (same results; live odometry this much later)
  time_offset: 0.0           # t_C (s): an image stamped t was exposed at t + t_C
  time_offset_search_s: 0.05 # opt_time_offset: t_C is first aligned by rotation within +- this of time_offset (s)
  mask_radius: 320           # the fisheye image is valid within this of (u0, v0) (px)

# --- estimator: the continuous-time fixed-lag smoother (paper Sec. IV) -------------------------
estimator:
  knot_dt: 0.03              # knot spacing of the cubic B-spline trajectory (s)
  eta: 4                     # window length in knots: a window of eta * knot_dt is solved each time
  point_sigma: 0.05          # noise of a LiDAR point along the plane normal (m)
  lidar_loss:
    type: huber              # robust loss of the point-to-plane residuals: huber, cauchy or none
    scale: 3.0               # where the loss stops being quadratic (in sigmas)
  init_velocity_sigma: 0.1   # velocity factor that initializes new control points (m/s, Eq. 25)
  output_rate_hz: 100        # poses written to trajectory.tum (Hz)
  max_points_per_window: 1200  # at most this many LiDAR points in one window (subsampled)
  lidar_wait_s: 0.5          # a window waits at most this long for a late or silent LiDAR (s)
  # online temporal calibration (paper Sec. V-C2; README "Online temporal calibration")
  opt_time_offset: false     # estimate t_I and t_C against the LiDAR (the time base)
  time_offset_delay_s: 1.0   # ... from this long after the first motion on (s; held in windows without motion enough to tell them)
  time_offset_max_step_s: 0.003  # an offset moves at most this far in one window (s)
  imu_time_offset_walk: 3.0e-4     # random walk of t_I (s/sqrt(s)): how fast the prior forgets it ...
  imu_time_offset_settled_walk: 1.0e-4  # ... once settled, and in the second run
  camera_time_offset_walk: 1.0e-4  # ... of t_C
  time_offset_rerun: true      # once they settle, start again from the first message with them
  time_offset_rerun_max_s: 30.0         # ... if within this much data (s; the messages are kept until then)
  time_offset_rerun_min_change_s: 1.0e-3  # ... and one moved more than this from its configured value (s)
  smoothing_lag_s: 1.0       # marginalized knots within this lag follow each window (fixed-lag smoother); poses are final this much later (s)
  gravity_tilt_sigma: 0.02    # gravity direction estimated (prior of its tilt, rad; 0: held along -z, the paper's):
                             # a static start cannot tell an accelerometer bias across gravity from a tilt

# --- static IMU initialization (Sec. V-C1) -----------------------------------------------------
init:
  window_s: 0.5              # length of the static period averaged (s)
  max_gyro_std: 0.05         # static if every gyro axis' std stays below this (rad/s)
  max_gyro_mean: 0.05        # ... and its mean rate (rad/s): a steady turn is no static period
  max_accel_std: 0.3         # ... and every accelerometer axis' std below this (m/s^2)
  max_gravity_error: 0.5     # |mean specific force| within this of the gravity (m/s^2)
  motion_sigmas: 4.0         # held still (zero velocity) until a window's mean gyro or specific force
                             # leaves the static period's by this many standard errors (0: not held)

# --- LiDAR features: curvature-based planar points (LOAM-style, per ring) ----------------------
features:
  min_range: 1.0             # points nearer than this are ignored (m)
  max_range: 100.0           # points farther than this are ignored (m)
  neighbors: 5               # ring neighbours on each side for the smoothness
  planar_threshold: 0.005    # smoothness below which a point is planar (rad; see feature_extractor.h;
                             # 0.005 passes most points of noisy planes, rejects corners within 1 point)
  sectors: 6                 # sectors per ring; at most max_per_sector planar points per sector
  max_per_sector: 20         # planar points kept per sector, smoothest first
  max_column_gap: 3          # ring neighbours farther apart (missing returns) break the neighbourhood
  depth_jump: 0.1            # a range jump by this fraction breaks it too (occlusions)
  reject_unreliable: true    # drop points on surfaces nearly parallel to the beam ...
  max_incidence_deg: 75.0    # ... beyond this incidence (deg)
  voxel: 0.4                 # voxel downsampling of the planar points of a scan (m)

# --- local map of keyscans and point-to-plane association ---------------------------------------
map:
  voxel: 1.0                 # hash voxel edge (m); neighbours are searched in the 8 around a point's octant
  max_points_per_voxel: 20   # map density: at most this many points per voxel ...
  min_spacing: 0.15          # ... none closer than this (m)
  radius: 80.0               # the map keeps what lies within this of the current position (m)
  keyscan_distance: 0.3      # a scan becomes a keyscan after this motion (m) ...
  keyscan_angle_deg: 5.0     # ... or this rotation (deg) ...
  keyscan_time: 0.0          # ... or this time (s) since the last keyscan (0: never by time alone)
  knn: 5                     # plane fit of the k nearest map points
  max_neighbor_distance: 1.0 # all within this of the point (m)
  plane_threshold: 0.1       # and within this of the fitted plane (m)
  min_plane_spread: 0.05     # and spread in 2-D: middle / largest eigenvalue of their scatter (a scan line is no plane)

# --- Ceres Levenberg-Marquardt -----------------------------------------------------------------
solver:
  max_iterations: 6          # iterations per solve
  association_rounds: 1      # one association per window: with the camera a second round costs 40 % of the solve
                             # and changed the APE by < 0.3 mm on the simulated sequences (paper: 2)
  linear_solver: dense_schur  # eliminates the inverse distances first; or dense_normal_cholesky, dense_qr, sparse_normal_cholesky
  threads: 1                 # the single estimator thread of the benchmarks
  initial_trust_region_radius: 1.0e8  # LM's first damping: small (the window starts near its optimum)
  function_tolerance: 1.0e-4  # a solve stops when an iteration gains less than this fraction of the cost (Ceres: 1e-6):
                             # with the camera that halves the iterations, APE unchanged to 0.1 mm (hall drone)

# --- visual front end: Shi-Tomasi corners tracked by KLT (paper Sec. V-B1) -----------------------
tracker:
  max_features: 150        # features kept per image
  min_distance: 25           # minimum distance between features (px)
  min_new_features: 15       # new corners are searched for when at least this many are missing
  quality: 0.01              # Shi-Tomasi quality level, relative to the best corner
  block_size: 3              # corner detector block (px)
  pyramid_levels: 3          # KLT pyramid levels
  window: 15                 # KLT window (px)
  max_fb_error: 0.5          # forward-backward check: a feature tracked back farther than this is lost (px)
  ransac_threshold: 1.0      # essential-matrix RANSAC on bearings: px on a virtual focal of 460 px
  equalize: true             # CLAHE histogram equalization before tracking
  border: 5.0                # features this close to the border are dropped (px)

# --- visual keyframe window, landmarks and reprojection factors (Sec. V-B2) ---------------------
visual:
  window_size: 30            # frames in the keyframe window (paper: 10), the newest included; 30 at 20 Hz:
                             # longer tracks hold the scale where the LiDAR sees only ground (60 s open field,
                             # seeds 1-3: 0.66 / 0.35 / 0.78 m with sigma_px 0.7, 1.79 / 1.01 / 2.30 m with 10 and 1.5)
  min_parallax_px: 10.0      # keyframe: rotation-compensated parallax to the last keyframe (px @ 460) ...
  min_tracked: 30            # ... or fewer features shared with it
  min_observations: 3        # triangulate a landmark seen in this many frames ...
  min_triangulation_angle_deg: 0.5  # ... whose rays span at least this angle (0.5: the far objects of an open
                                    # field, the only reference of the yaw there, are triangulated too)
  max_reprojection_px: 3.0   # every observation of a new landmark within this of its projection (px)
  min_depth: 0.3             # anchor depth range of a landmark (m)
  max_depth: 2000.0
  sigma_px: 0.7              # pixel noise of an observation (the tracker on renders: median 0.2 px per image)
  track_drift_px: 1.5        # and its growth with the time since the anchor's: sqrt(sigma_px^2 + drift^2 t) px; the
                             # fisheye tracker on the open field drifts ~1 px (median) in 1 s, p90 4.7 px (0: off)
  loss:
    type: huber              # robust loss of the reprojection residuals: huber, cauchy or none
    scale: 2.0               # in sigmas
  outlier_px: 4.0            # after a window, observations farther than this from their projection go (px)
  marginalize_landmarks: true  # oldest keyframe's landmarks into the prior (false: re-anchored, no visual prior)
  lidar_depth_sigma: 0.05     # a new landmark on a plane of the LiDAR map takes its depth as a prior (noise along
                             # the normal, m; 0: off, the paper): it fixes the scale the monocular camera cannot
  persistent_min_depth: 30.0  # a landmark this far (m) that is still tracked when its anchor keyframe is
                             # marginalized stays a state until lost: the open field's far objects, its only yaw
                             # reference, are observed for as long as they are tracked (0: off, the paper)
  max_persistent: 64         # at most this many at once (each is a state of the prior)

# --- loop closure (paper Sec. V-C3; off as in the paper's configs; README "Loop closure") -------
loop:
  enable: false
  search_radius: 10.0        # a candidate: the nearest past keyscan within this (m) ...
  min_time_gap_s: 30.0       # ... at least this much older (s) ...
  min_index_gap: 50          # ... and this many keyscans back
  min_interval_s: 5.0        # at most one verification per this much data (s)
  submap_half_width: 10      # the submap: the keyscans within this many of the candidate
  keyscan_voxel: 0.4         # keyscans kept downsampled to this voxel (m)
  icp_iterations: 30         # point-to-plane ICP against the submap (the plane fit is the map's)
  icp_max_residual: 0.5      # residuals beyond this are left out (m)
  fitness_threshold: 0.1     # accepted: RMS point-to-plane distance of the inliers below this (m) ...
  min_inlier_ratio: 0.4      # ... with this fraction of the keyscan's points on the submap's planes ...
  min_constraint: 0.02       # ... whose planes constrain every direction (0-1/3; the ground alone: 0) ...
  max_correction_m: 1.0      # ... and a correction below this plus max_correction_per_m of the path since
  max_correction_per_m: 0.05 #     the candidate (m, m/m) ...
  max_correction_rad: 0.1    # ... and below this rotation (rad)
  odometry_sigma_m: 0.01     # pose graph: odometry edges' sigmas per sqrt(m) travelled
  odometry_sigma_rad: 0.001
  loop_sigma_m: 0.05         # ... the loop edge's
  loop_sigma_rad: 0.005
  loop_sigma_tilt_rad: 0.1   # ... about its roll and pitch: weak (gravity knows them better than a registration)
  async: true                # the correction on its own thread while the odometry goes on (false: in line)
