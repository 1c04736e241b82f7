# The base of every CLIC / CLIC2 config (config/<dataset>/clic*.yaml start with `base: ../base_clic.yaml`):
# CLIO's base and what the camera changes. Every option, its default and meaning: docs/configuration.md.
base: base_clio.yaml

solver:
  linear_solver: dense_schur  # the landmarks' inverse distances are eliminated first
  association_rounds: 1       # the camera holds the window between associations: one round suffices
  function_tolerance: 1.0e-4  # stop once an iteration gains less than this fraction (the iterations halve)

visual:
  lidar_depth_sigma: 0.05     # a new landmark on a plane of the LiDAR map takes its depth as a prior (m)
