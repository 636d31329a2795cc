kestrel_add_module(kestrel_algo_stationary LAYER algo
  SOURCES stationary_check.cpp
  DEPS kestrel_rt_containers kestrel_algo_types Eigen3::Eigen)
