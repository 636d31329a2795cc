kestrel_add_test(test_features SOURCES test_features.cpp DEPS kestrel_algo_features opencv_imgproc Eigen3::Eigen)
