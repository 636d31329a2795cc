# kestrel: the firmware on the board (Linux HAL: V4L2 camera, termios UART to the FCU,
# optional TFmini rangefinder; or a Y4M file as the camera for bench tests).
kestrel_add_firmware(kestrel SOURCES main_kestrel.cpp
  DEPS kestrel_app_core kestrel_app_service kestrel_hal_linux kestrel_hal_y4m kestrel_hal_fcu kestrel_rt_realtime kestrel_rt_clock)
install(TARGETS kestrel RUNTIME DESTINATION bin)
install(FILES kestrel.example.yaml DESTINATION share/kestrel)
