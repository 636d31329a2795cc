# kestrel-sim: the Application on the hal/sim fakes in virtual time (closed-loop host simulation).
# The heap counter (rtos_shim/heap) is linked into kestrel-sim only, never into the board binary.
kestrel_add_firmware(kestrel-sim SOURCES main_sim.cpp sim_report.cpp suite.cpp malloc_counter.cpp
  DEPS kestrel_app_core kestrel_app_eval kestrel_hal_sim kestrel_hal_fcu kestrel_hal_linux kestrel_rt_heap opencv_core opencv_imgproc)
target_compile_definitions(kestrel-sim PRIVATE KESTREL_SIM_SCENARIO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scenarios")
