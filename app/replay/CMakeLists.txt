# kestrel-replay: offline replay of footage (front end + tracker + selection) and of flight logs.
kestrel_add_module(kestrel_app_replay LAYER app
  SOURCES y4m_file.cpp annotate.cpp video_replay.cpp log_replay.cpp
  DEPS kestrel_app_core kestrel_algo_select kestrel_app_config kestrel_algo_camera kestrel_hal_flightlog kestrel_hal_y4m opencv_core opencv_imgproc)
add_executable(kestrel-replay main_replay.cpp)
target_link_libraries(kestrel-replay PRIVATE kestrel_app_replay)
target_compile_options(kestrel-replay PRIVATE ${KESTREL_WARNINGS})
