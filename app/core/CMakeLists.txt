# app/core: the composition root's reusable part: the vision pipeline, the Application with its
# task table, and the YAML configuration. The executables (app/kestrel, app/sim, app/replay)
# are thin mains around it.
kestrel_add_module(kestrel_app_core LAYER app SOURCES vision_pipeline.cpp app_config.cpp application.cpp app_recorder.cpp app_params.cpp
                   DEPS kestrel_algo_frontend kestrel_algo_mtt kestrel_algo_select kestrel_algo_target kestrel_algo_stationary kestrel_algo_camera kestrel_algo_control kestrel_app_config kestrel_hal_fcu kestrel_hal_flightlog kestrel_rt_executive opencv_core opencv_imgproc)
