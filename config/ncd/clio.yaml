# Newer College, CLIO: the OS1-64 and its IMU.
# rosrun clic clic_offline --config config/ncd/clio.yaml --bag BAG --out DIR

# --- IMU: the Ouster OS1-64's internal IMU, z up; noise densities of the paper's configs --------
imu:
  topic: /os1_cloud_node/imu
  rate_hz: 100
  gyro_noise: 2.0e-4
  gyro_walk: 4.0e-6
  accel_noise: 1.2e-3
  accel_walk: 1.0e-4
  gravity: 9.81
  time_offset: 0.0           # t_I (s): a sample stamped t was measured at t + t_I on the LiDAR clock
  max_gyro: 34.9             # full scale (rad/s; 2000 deg/s): samples at or beyond it are saturated, dropped
  max_accel: 156.9           # ... (m/s^2; 16 g)
  adaptive_noise: true       # the IMU factors' noise from their residuals: what the spline cannot follow
  adaptive_noise_memory_s: 1.0  # ... averaged over this much data (s)
  max_noise_scale: 50.0      # ... at most this times the white noise above

# --- LiDARs ------------------------------------------------------------------------------------
lidars:
  - topic: /os1_cloud_node/points    # Ouster OS1-64
    stamp: scan_start        # Newer College stamps a scan at its start
    scan_period: 0.1
    T_imu_lidar: [-1, 0, 0, -0.006253,  0, -1, 0, 0.011775,  0, 0, 1, -0.028535,  0, 0, 0, 1]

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
  max_points_per_window: 1500  # at most this many LiDAR points in one window (subsampled)
  lidar_wait_s: 0.5          # a window waits at most this long for a late or silent LiDAR (s)
  # online temporal calibration (paper Sec. V-C2; README "Online temporal calibration")
  opt_time_offset: false     # estimate t_I against the LiDAR (the time base)
  time_offset_delay_s: 1.0   # ... from this long after the first motion on (s; held in windows without motion enough to tell them)
  time_offset_max_step_s: 0.003  # an offset moves at most this far in one window (s)
  imu_time_offset_walk: 3.0e-4     # random walk of t_I (s/sqrt(s)): how fast the prior forgets it ...
  imu_time_offset_settled_walk: 1.0e-4  # ... once settled, and in the second run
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
  max_per_sector: 10         # planar points kept per sector, smoothest first
  max_column_gap: 3          # ring neighbours farther apart (missing returns) break the neighbourhood
  depth_jump: 0.1            # a range jump by this fraction breaks it too (occlusions)
  reject_unreliable: true    # drop points on surfaces nearly parallel to the beam ...
  max_incidence_deg: 75.0    # ... beyond this incidence (deg)
  voxel: 0.5                 # voxel downsampling of the planar points of a scan (m)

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
  association_rounds: 2      # associate, solve, re-associate, solve again (paper: 2)
  linear_solver: dense_normal_cholesky  # or dense_qr, dense_schur, sparse_normal_cholesky (SuiteSparse)
  threads: 1                 # the single estimator thread of the benchmarks
  initial_trust_region_radius: 1.0e8  # LM's first damping: small (the window starts near its optimum)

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
