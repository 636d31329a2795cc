kestrel_add_test(test_select
  SOURCES test_select.cpp
  DEPS kestrel_algo_select opencv_imgproc opencv_core)
