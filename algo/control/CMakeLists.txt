# Target-following controller: virtual camera frame (eqs. 13-14), position (15), heading
# (16-19), height PID, follow state machine. Pure computation; time comes in as an argument.
kestrel_add_module(kestrel_algo_control LAYER algo
  SOURCES virtual_frame.cpp position_controller.cpp heading_controller.cpp height_controller.cpp
          target_velocity_observer.cpp lost_continue.cpp follow_controller.cpp
  DEPS kestrel_rt_containers kestrel_algo_types Eigen3::Eigen)
