# NTU VIRAL, CLIO: the horizontal LiDAR and the IMU.
# rosrun clic clic_offline --config config/viral/clio.yaml --bag BAG --out DIR
# Every option, its default and meaning: docs/configuration.md.
base: ../base_clio.yaml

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
