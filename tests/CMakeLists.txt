# Tests: one folder per module (picked up automatically), support/ for shared helpers.
# kestrel_add_test(<name> SOURCES ... DEPS ...) makes a Catch2 executable registered with ctest.
# Tests may link anything, including opencv_calib3d as a reference oracle.
function(kestrel_add_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE kestrel_test_main ${T_DEPS})
  target_compile_options(${name} PRIVATE ${KESTREL_WARNINGS})
  add_test(NAME ${name} COMMAND ${name} --order lex)
  set_tests_properties(${name} PROPERTIES WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  if(T_TIMEOUT)
    set_tests_properties(${name} PROPERTIES TIMEOUT ${T_TIMEOUT})
  endif()
  if(T_LABELS)
    set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}")
  endif()
endfunction()


kestrel_add_subfolders()
