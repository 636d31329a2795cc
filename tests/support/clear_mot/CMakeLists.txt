# CLEAR-MOT metrics (MOTA, MOTP, ID switches, fragmentations) for tracker tests. Test support:
# a plain static library, reusable by any test. tests/support/CMakeLists.txt does not pick up
# subfolders, so users add it with:
#   if(NOT TARGET kestrel_test_clearmot)
#     add_subdirectory(${PROJECT_SOURCE_DIR}/tests/support/clear_mot ${PROJECT_BINARY_DIR}/tests/support/clear_mot)
#   endif()
add_library(kestrel_test_clearmot STATIC clear_mot.cpp)
target_include_directories(kestrel_test_clearmot PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_test_clearmot PUBLIC kestrel_app_eval)
target_compile_options(kestrel_test_clearmot PRIVATE ${KESTREL_WARNINGS})
