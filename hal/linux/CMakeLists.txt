# Linux drivers: V4L2 camera (behind an ioctl/mmap seam), termios UART, TFmini rangefinder,
# systemd notification (sd_notify protocol, no libsystemd).
kestrel_add_module(kestrel_hal_linux LAYER hal
  SOURCES serial_port.cpp tfmini_parser.cpp tfmini.cpp v4l2_camera.cpp udp_link.cpp sd_notify.cpp
  DEPS kestrel_hal_interfaces kestrel_rt_clock kestrel_rt_containers)
