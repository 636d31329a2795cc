kestrel_add_module(kestrel_algo_motion_seg LAYER algo
  SOURCES motion_seg.cpp
  DEPS kestrel_algo_geometry Eigen3::Eigen)
