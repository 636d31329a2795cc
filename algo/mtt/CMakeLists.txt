# R-RANSAC multiple-target tracker (Kestrel issue 4). See tracker.h.
kestrel_add_module(kestrel_algo_mtt LAYER algo
  SOURCES frame_transform.cpp kalman.cpp measurement_window.cpp ransac_init.cpp tracker.cpp
  DEPS kestrel_rt_containers kestrel_algo_types Eigen3::Eigen)
