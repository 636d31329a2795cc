# Track selection: closest-to-centre / user-ID policies with hysteresis, appearance profile
# (HSV / grey histogram via imgproc) for re-identification after loss or occlusion.
kestrel_add_module(kestrel_algo_select LAYER algo
  SOURCES appearance.cpp track_selector.cpp
  DEPS kestrel_algo_types Eigen3::Eigen opencv_core opencv_imgproc)
