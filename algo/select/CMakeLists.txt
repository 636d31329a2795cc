# Track selection: closest-to-centre / user-ID policies with hysteresis, appearance profile
# (HSV / grey histogram via imgproc) for re-identification after loss or occlusion; designation
# commands from image coordinates.
kestrel_add_module(kestrel_algo_select LAYER algo
  SOURCES appearance.cpp track_selector.cpp designation.cpp
  DEPS kestrel_rt_containers kestrel_algo_types kestrel_algo_camera Eigen3::Eigen opencv_core opencv_imgproc)
