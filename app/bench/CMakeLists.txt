# kestrel-bench: benchmarks (not firmware: may link calib3d as the paper's reference pipeline).
# Every bench_*.cpp here is compiled in; each links against whatever project libraries exist.
file(GLOB _bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
add_executable(kestrel-bench main_bench.cpp ${_bench_sources})
target_include_directories(kestrel-bench PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_options(kestrel-bench PRIVATE ${KESTREL_WARNINGS})
# Link every project library (benchmarks are the top of the tree); deferred to the end of the
# top-level directory so that modules defined after this folder are included.
function(_kestrel_bench_link)
  foreach(layer rt algo hal app)
    get_property(_l GLOBAL PROPERTY KESTREL_LIBS_${layer})
    target_link_libraries(kestrel-bench PRIVATE ${_l})
  endforeach()
endfunction()
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL _kestrel_bench_link)
target_link_libraries(kestrel-bench PRIVATE Eigen3::Eigen opencv_core opencv_imgproc opencv_video)
if(KESTREL_HAVE_CALIB3D)
  target_link_libraries(kestrel-bench PRIVATE opencv_calib3d)
  target_compile_definitions(kestrel-bench PRIVATE KESTREL_HAVE_CALIB3D=1)
endif()
