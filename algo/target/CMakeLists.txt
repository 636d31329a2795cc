# The designated target: an appearance model (NCC template, multi-scale) of the one target the
# user chose, searched where the homography and its track predict it, fused into its R-RANSAC
# track as a measurement; re-acquisition after a loss.
kestrel_add_module(kestrel_algo_target LAYER algo
  SOURCES target_model.cpp designated_target.cpp
  DEPS kestrel_rt_containers kestrel_algo_types kestrel_algo_camera kestrel_algo_mtt kestrel_algo_select Eigen3::Eigen opencv_core)
