# Replay sources. kestrel_hal_y4m: YUV4MPEG2 files as a hal::Camera.
kestrel_add_module(kestrel_hal_y4m LAYER hal SOURCES y4m_camera.cpp DEPS kestrel_hal_interfaces kestrel_rt_clock)
