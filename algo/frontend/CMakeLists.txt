kestrel_add_module(kestrel_algo_frontend LAYER algo
  SOURCES frontend.cpp clustering.cpp
  DEPS kestrel_algo_features kestrel_algo_camera kestrel_algo_geometry kestrel_algo_motion_seg kestrel_algo_types
       kestrel_rt_containers Eigen3::Eigen opencv_core)
