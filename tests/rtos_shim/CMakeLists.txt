kestrel_add_test(test_rtos_shim
  SOURCES test_containers.cpp test_executive.cpp test_alloc_guard.cpp test_realtime.cpp
  DEPS kestrel_rt_executive kestrel_rt_realtime)
