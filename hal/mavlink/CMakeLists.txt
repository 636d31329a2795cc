# MAVLink v2 codec (table-driven, pure) and the FCU protocol on top of it.
kestrel_add_module(kestrel_hal_mavlink LAYER hal
  SOURCES message_table.cpp messages.cpp frame.cpp parser.cpp
  DEPS kestrel_rt_containers)
