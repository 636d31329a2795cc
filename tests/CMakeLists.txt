# Tests: one folder per module (picked up automatically), support/ for shared helpers.
# kestrel_add_test(<name> SOURCES ... DEPS ...) makes a Catch2 executable registered with ctest.
# Tests may link anything, including opencv_calib3d as a reference oracle.
# Real footage (../shared/data/real, see its SOURCES.md) lives beside the checkout, not in it.
# Every test gets its folder as KESTREL_SHARED_DIR; tests that need it say so (WARN) when absent.
if(NOT KESTREL_SHARED_DIR)
  foreach(_cand "${PROJECT_SOURCE_DIR}/../shared" "/work/shared")
    if(EXISTS "${_cand}/data/real/uav123_car14")
      get_filename_component(_cand "${_cand}" ABSOLUTE)
      set(KESTREL_SHARED_DIR "${_cand}" CACHE PATH "folder holding data/real (real footage)")
      break()
    endif()
  endforeach()
endif()
if(KESTREL_SHARED_DIR)
  message(STATUS "Kestrel: real footage from ${KESTREL_SHARED_DIR}/data/real")
else()
  message(WARNING "Kestrel: no shared/data/real beside the checkout (set -DKESTREL_SHARED_DIR=...): "
                  "the real-footage tests will say they did not run")
endif()

function(kestrel_add_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE kestrel_test_main ${T_DEPS})
  target_compile_options(${name} PRIVATE ${KESTREL_WARNINGS})
  target_compile_definitions(${name} PRIVATE KESTREL_SHARED_DIR="${KESTREL_SHARED_DIR}")
  add_test(NAME ${name} COMMAND ${name} --order lex)
  set_tests_properties(${name} PROPERTIES WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  if(CMAKE_CROSSCOMPILING_EMULATOR)
    # Lets a test tell qemu-user's gaps (e.g. termios baud read-back) from real failures.
    set_tests_properties(${name} PROPERTIES ENVIRONMENT "KESTREL_UNDER_EMULATOR=1")
  endif()
  if(T_TIMEOUT)
    set_tests_properties(${name} PROPERTIES TIMEOUT ${T_TIMEOUT})
  endif()
  if(T_LABELS)
    set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}")
  endif()
endfunction()


kestrel_add_subfolders()
