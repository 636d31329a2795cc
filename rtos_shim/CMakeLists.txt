# rtos_shim: the platform's services. Bottom layer: uses the C++ standard library only.
kestrel_add_module(kestrel_rt_containers LAYER rt INTERFACE)
kestrel_add_module(kestrel_rt_clock LAYER rt SOURCES clock/posix_clock.cpp DEPS kestrel_rt_containers)
kestrel_add_module(kestrel_rt_executive LAYER rt SOURCES executive/executive.cpp executive/task_stats.cpp
                   DEPS kestrel_rt_clock kestrel_rt_containers)
kestrel_add_module(kestrel_rt_realtime LAYER rt SOURCES realtime/realtime.cpp DEPS kestrel_rt_containers)
# Heap-allocation counter for tests and the simulator (interposes malloc; never linked into the
# board binary).
kestrel_add_module(kestrel_rt_heap LAYER rt SOURCES heap/heap_counter.cpp)
