# Newer College, CLIO: the OS1-64 and its IMU.
# rosrun clic clic_offline --config config/ncd/clio.yaml --bag BAG --out DIR
# Every option, its default and meaning: docs/configuration.md.
base: ../base_clio.yaml

imu:                         # the Ouster OS1-64's internal IMU, z up; noise densities of the paper's configs
  topic: /os1_cloud_node/imu
  rate_hz: 100
  gyro_noise: 2.0e-4         # rad/s/sqrt(Hz)
  gyro_walk: 4.0e-6          # rad/s^2/sqrt(Hz)
  accel_noise: 1.2e-3        # m/s^2/sqrt(Hz)
  accel_walk: 1.0e-4         # m/s^3/sqrt(Hz)

lidars:
  - topic: /os1_cloud_node/points  # Ouster OS1-64
    stamp: scan_start        # Newer College stamps a scan at its start
    T_imu_lidar: [-1, 0, 0, -0.006253,  0, -1, 0, 0.011775,  0, 0, 1, -0.028535,  0, 0, 0, 1]

estimator:
  max_points_per_window: 1500  # 64 beams: more points per window (subsampled beyond)

features:                    # 64 beams: fewer points per ring sector, a coarser voxel
  max_per_sector: 10
  voxel: 0.5                 # m
