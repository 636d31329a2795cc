kestrel_add_test(test_hal
  SOURCES test_interfaces.cpp test_tfmini.cpp test_v4l2.cpp test_serial_loopback.cpp test_y4m.cpp test_udp_link.cpp test_sd_notify.cpp
  DEPS kestrel_hal_interfaces kestrel_hal_linux kestrel_hal_mavlink kestrel_hal_y4m util)
