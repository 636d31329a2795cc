kestrel_add_test(test_mavlink SOURCES test_codec.cpp test_fcu_protocol.cpp test_clock_sync.cpp test_mode_manager.cpp test_gcs_protocol.cpp test_tlog_file.cpp
  test_link_security.cpp test_command_gate.cpp test_signing.cpp
  DEPS kestrel_hal_mavlink kestrel_hal_fcu)
