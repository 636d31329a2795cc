# libFuzzer targets (clang only, KESTREL_FUZZ=ON). Each fuzzer compiles the code under test
# itself so that code is instrumented; -fsanitize=fuzzer,address,undefined is used on these
# executables only. Added by tests/CMakeLists.txt when the tests are built, and by the
# top-level CMakeLists.txt when KESTREL_BUILD_TESTS is OFF (the host-fuzz preset).
if(NOT KESTREL_FUZZ)
  return()
endif()
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "KESTREL_FUZZ needs clang (libFuzzer); fuzz targets not built")
  return()
endif()
set(_fz_flags -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
function(kestrel_add_fuzzer name)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${_fz_flags} ${KESTREL_WARNINGS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  set_property(GLOBAL APPEND PROPERTY KESTREL_FUZZERS ${name})
endfunction()
set(_m ${PROJECT_SOURCE_DIR}/hal/mavlink)
kestrel_add_fuzzer(fuzz_mavlink_parser fuzz_mavlink_parser.cpp
  ${_m}/parser.cpp ${_m}/frame.cpp ${_m}/message_table.cpp)
kestrel_add_fuzzer(fuzz_tfmini_parser fuzz_tfmini_parser.cpp ${PROJECT_SOURCE_DIR}/hal/linux/tfmini_parser.cpp)
kestrel_add_fuzzer(fuzz_y4m_reader fuzz_y4m_reader.cpp ${PROJECT_SOURCE_DIR}/hal/replay/y4m_camera.cpp)
kestrel_add_fuzzer(fuzz_fcu_protocol fuzz_fcu_protocol.cpp
  ${_m}/fcu_protocol.cpp ${_m}/command_gate.cpp ${_m}/signing.cpp ${_m}/sha256.cpp ${_m}/tlog.cpp
  ${_m}/parser.cpp ${_m}/frame.cpp ${_m}/message_table.cpp)
set(_fl ${PROJECT_SOURCE_DIR}/hal/flightlog)
kestrel_add_fuzzer(fuzz_flight_log fuzz_flight_log.cpp ${_fl}/log_reader.cpp ${_fl}/crc32.cpp)
add_custom_target(kestrel_fuzzers DEPENDS fuzz_mavlink_parser fuzz_tfmini_parser fuzz_y4m_reader fuzz_fcu_protocol
                  fuzz_flight_log)
