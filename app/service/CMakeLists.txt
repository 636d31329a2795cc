# kestrel_app_service: Kestrel as a systemd service (Type=notify, WatchdogSec=): READY/STOPPING,
# and the health task's WATCHDOG=1 + STATUS=<follow state> through hal/linux's SdNotifier.
kestrel_add_module(kestrel_app_service LAYER app SOURCES service_notifier.cpp
                   DEPS kestrel_app_core kestrel_hal_linux kestrel_algo_control)
