kestrel_add_module(kestrel_algo_camera LAYER algo SOURCES camera_model.cpp DEPS kestrel_algo_types Eigen3::Eigen)
