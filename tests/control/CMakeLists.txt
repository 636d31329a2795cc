kestrel_add_test(test_control
  SOURCES test_virtual_frame.cpp test_follow.cpp test_height.cpp
  DEPS kestrel_algo_control)
