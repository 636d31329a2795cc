# HAL interfaces (header-only): Camera, Imu, Rangefinder, FcuLink; clock from rtos_shim.
kestrel_add_module(kestrel_hal_interfaces LAYER hal INTERFACE DEPS kestrel_rt_containers kestrel_rt_clock)
