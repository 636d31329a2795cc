# Data types that cross algo module boundaries (front end -> tracker -> selection -> control).
kestrel_add_module(kestrel_algo_types LAYER algo INTERFACE DEPS kestrel_rt_containers Eigen3::Eigen)
