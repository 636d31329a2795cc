# Catch2 main (compiled once) and the allocation guard.
add_library(kestrel_test_main STATIC catch_main.cpp alloc_guard.cpp)
target_include_directories(kestrel_test_main PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_test_main PUBLIC Catch2::Catch2 Eigen3::Eigen kestrel_rt_heap)
target_compile_options(kestrel_test_main PRIVATE ${KESTREL_WARNINGS})
