# The base of every CLIO / CLIO2 config (config/<dataset>/clio*.yaml start with `base: ../base_clio.yaml`):
# what the datasets share and differs from the defaults in code. Every option, its default and
# meaning: docs/configuration.md.

features:
  planar_threshold: 0.005    # planar if the smoothness c_i is below this (rad; the module's 0.002 keeps
                             # too few points on the Ouster and Velodyne rings of the datasets)
