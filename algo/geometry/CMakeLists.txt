kestrel_add_module(kestrel_algo_geometry LAYER algo
  SOURCES ransac.cpp homography.cpp essential.cpp
  DEPS Eigen3::Eigen)
