# MAVLink v2 codec (table-driven, pure) and the FCU protocol on top of it.
kestrel_add_module(kestrel_hal_mavlink LAYER hal
  SOURCES message_table.cpp frame.cpp parser.cpp sha256.cpp signing.cpp command_gate.cpp
  DEPS kestrel_rt_containers)
kestrel_add_module(kestrel_hal_fcu LAYER hal
  SOURCES fcu_protocol.cpp tlog.cpp tlog_file.cpp mode_manager.cpp param_protocol.cpp gcs_protocol.cpp
  DEPS kestrel_hal_mavlink kestrel_hal_interfaces kestrel_rt_clock kestrel_rt_containers)
