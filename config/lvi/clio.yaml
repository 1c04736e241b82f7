# LVI-SAM dataset, CLIO: the VLP-16 and the IMU.
# rosrun clic clic_offline --config config/lvi/clio.yaml --bag BAG --out DIR
# Every option, its default and meaning: docs/configuration.md.
base: ../base_clio.yaml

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
