kestrel_add_module(kestrel_algo_features LAYER algo SOURCES feature_tracker.cpp
                   DEPS Eigen3::Eigen opencv_core)
