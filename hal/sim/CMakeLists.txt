# hal/sim: the simulated world, renderer, vehicle and FCU, sensor fakes, fault injection and
# scenario loader behind kestrel-sim. A SIM module: may use algo/camera and OpenCV core/imgproc.
kestrel_add_module(kestrel_hal_sim LAYER hal SIM
  SOURCES world.cpp renderer.cpp vehicle.cpp sim_uart.cpp sim_fcu.cpp simulator.cpp scenario.cpp
  DEPS kestrel_hal_interfaces kestrel_hal_mavlink kestrel_rt_clock kestrel_rt_containers kestrel_algo_camera Eigen3::Eigen
       opencv_core opencv_imgproc)
