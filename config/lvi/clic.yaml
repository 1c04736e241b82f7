# LVI-SAM dataset, CLIC: the VLP-16, the IMU and the fisheye camera.
# rosrun clic clic_offline --config config/lvi/clic.yaml --bag BAG --out DIR
# Every option, its default and meaning: docs/configuration.md.
base: ../base_clic.yaml

imu:                         # Microstrain 3DM-GX5, z down; noise densities of the paper's configs
  topic: /imu_raw
  rate_hz: 500
  gyro_noise: 1.0e-3         # rad/s/sqrt(Hz)
  gyro_walk: 2.0e-6          # rad/s^2/sqrt(Hz)
  accel_noise: 8.0e-3        # m/s^2/sqrt(Hz)
  accel_walk: 5.0e-5         # m/s^3/sqrt(Hz)

lidars:
  - topic: /points_raw       # Velodyne VLP-16
    stamp: scan_start        # the LVI-SAM bags stamp a scan at its start; 'time' is s after it
    # LVI-SAM's extrinsicRot diag(-1, 1, -1) relates the axes; no translation
    T_imu_lidar: [-1, 0, 0, 0,  0, 1, 0, 0,  0, 0, -1, 0,  0, 0, 0, 1]

# fisheye in the MEI unified model, JPEG (DATASETS.md, LVI-SAM's params_camera.yaml)
camera:
  topic: /camera/image_raw/compressed  # sensor_msgs/CompressedImage (JPEG)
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
  mask_radius: 320           # the fisheye image is valid within this of (u0, v0) (px)

# The open field, where the LiDAR sees only the ground: far objects seen long (docs/method.md).
visual:
  window_size: 30            # keyframes (the paper's 10 see a far object for too short a span)
  min_triangulation_angle_deg: 0.5  # the far objects of an open field triangulate from small angles
  max_depth: 2000.0          # m
  sigma_px: 0.7              # px
  track_drift_px: 1.5        # px/sqrt(s): long tracks drift
  persistent_min_depth: 30.0 # landmarks beyond this outlive their anchor keyframe (m)
