# Tests of the R-RANSAC tracker (algo/mtt). The CLEAR-MOT helper lives in
# tests/support/clear_mot; tests/support/CMakeLists.txt does not descend into it, so it is added
# here (guarded, so that any other user may add it the same way).
if(NOT TARGET kestrel_test_clearmot)
  add_subdirectory(${PROJECT_SOURCE_DIR}/tests/support/clear_mot ${PROJECT_BINARY_DIR}/tests/support/clear_mot)
endif()
kestrel_add_test(test_mtt
  SOURCES test_frame_transform.cpp test_components.cpp test_tracker_quality.cpp test_tracker_degenerate.cpp
          test_clear_mot.cpp
  DEPS kestrel_algo_mtt kestrel_test_clearmot
  TIMEOUT 120)
