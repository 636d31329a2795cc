# The stopped-target check (algo/stationary) and the tracker's hold of a stopped track.
kestrel_add_test(test_stationary SOURCES test_stationary.cpp DEPS kestrel_algo_stationary kestrel_algo_mtt)
