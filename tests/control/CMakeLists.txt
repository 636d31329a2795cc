kestrel_add_test(test_control
  SOURCES test_virtual_frame.cpp test_follow.cpp test_height.cpp test_view_limit.cpp
  DEPS kestrel_algo_control)
