find_package(Threads REQUIRED)
kestrel_add_test(test_flightlog SOURCES test_flightlog.cpp DEPS kestrel_hal_flightlog Threads::Threads)
