kestrel_add_test(test_frontend SOURCES test_frontend.cpp test_frontend_real.cpp test_clustering.cpp
  DEPS kestrel_algo_frontend opencv_imgproc Eigen3::Eigen)
