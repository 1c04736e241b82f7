# Newer College, CLIC: the OS1-64, its IMU and the D435i infra1 camera.
# rosrun clic clic_offline --config config/ncd/clic.yaml --bag BAG --out DIR
# Every option, its default and meaning: docs/configuration.md.
base: ../base_clic.yaml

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

camera:                      # RealSense D435i infra1, rectified (DATASETS.md)
  topic: /camera/infra1/image_rect_raw  # sensor_msgs/Image mono8
  frame_id: camera_infra1_optical_frame
  model: pinhole             # [fx fy cx cy]
  width: 848
  height: 480
  intrinsics: [431.3873911369959, 430.2496176152663, 427.4407802012019, 238.52694867508183]
  # camera in the IMU frame (camera -> IMU), row-major 4x4
  T_imu_cam: [0.70992163, 0.02460003, 0.70385092, 0.04249269,
              -0.70414167, 0.00493623, 0.71004236, 0.06466842,
              0.01399269, -0.99968519, 0.02082624, -0.01845775,
              0, 0, 0, 1]
  time_offset: 0.0           # t_C (s). The real NCD bags need the paper's -0.060; our simulated ones are synchronized
