# NTU VIRAL, CLIC: the horizontal LiDAR, the IMU and the left camera.
# rosrun clic clic_offline --config config/viral/clic.yaml --bag BAG --out DIR
# Every option, its default and meaning: docs/configuration.md.
base: ../base_clic.yaml

imu:                         # VectorNav VN100, z down; noise densities of the paper's configs
  topic: /imu/imu
  rate_hz: 385
  gyro_noise: 6.1e-5         # rad/s/sqrt(Hz)
  gyro_walk: 3.4e-6          # rad/s^2/sqrt(Hz)
  accel_noise: 1.4e-3        # m/s^2/sqrt(Hz)
  accel_walk: 3.9e-4         # m/s^3/sqrt(Hz)

lidars:
  - topic: /os1_cloud_node1/points  # horizontal Ouster OS1-16
    stamp: scan_end          # NTU VIRAL stamps a scan at its end: it covers [stamp - scan_period, stamp]
    # LiDAR in the IMU frame (LiDAR -> IMU), row-major 4x4 (DATASETS.md)
    T_imu_lidar: [1, 0, 0, -0.050,  0, 1, 0, 0.0,  0, 0, 1, 0.055,  0, 0, 0, 1]

solver:
  association_rounds: 2      # with one LiDAR the second round still helps

camera:                      # the left camera of the stereo pair (DATASETS.md)
  topic: /left/image_raw     # sensor_msgs/Image mono8
  frame_id: left             # tf frame published for it (base_link -> left)
  model: pinhole-radtan      # [fx fy cx cy k1 k2 p1 p2]
  width: 752
  height: 480
  intrinsics: [431.3364265799752, 432.7527965378035, 354.8956286992647, 232.5508916495161,
               -0.300267420221178, 0.090544063693053, 3.330220891093334e-05, 8.989607188457415e-05]
  # camera in the IMU frame (camera -> IMU), row-major 4x4
  T_imu_cam: [0.02183084, -0.01312053, 0.99967558, 0.00552943,
              0.99975965, 0.00230088, -0.02180248, -0.12431302,
              -0.00201407, 0.99991127, 0.01316761, 0.01614686,
              0, 0, 0, 1]
