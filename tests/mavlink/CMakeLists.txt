kestrel_add_test(test_mavlink SOURCES test_codec.cpp test_fcu_protocol.cpp test_clock_sync.cpp
  DEPS kestrel_hal_mavlink kestrel_hal_fcu)
