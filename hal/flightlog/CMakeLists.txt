# Flight recorder (writer: lock-free ring + bounded flush + rotation), reader, replay HAL fakes.
kestrel_add_module(kestrel_hal_flightlog LAYER hal SOURCES crc32.cpp log_writer.cpp log_reader.cpp replay_hal.cpp
                   DEPS kestrel_hal_interfaces kestrel_rt_containers)
