# Interop with node-mavlink: interop_tool (Kestrel side) driven by run_interop.sh/interop.js.
# Skipped (exit 77) only when node is not installed.
add_executable(interop_tool interop_tool.cpp)
target_link_libraries(interop_tool PRIVATE kestrel_hal_mavlink)
target_compile_options(interop_tool PRIVATE ${KESTREL_WARNINGS})
add_test(NAME interop_mavlink
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_interop.sh ${CMAKE_CROSSCOMPILING_EMULATOR}
                 $<TARGET_FILE:interop_tool>)
# Both may install node-mavlink into this folder (npm ci): never at the same time.
set_tests_properties(interop_mavlink PROPERTIES LABELS interop SKIP_RETURN_CODE 77 TIMEOUT 300 RESOURCE_LOCK interop_node_modules)

# A ground station (node-mavlink) doing QGroundControl's camera-tracking sequence over UDP on
# loopback against kestrel-sim --realtime --gcs-udp (gcs_emulator.js says what it checks). Real
# time: not under emulation or the sanitizers, where the sim cannot keep the pace.
if(TARGET kestrel-sim AND NOT CMAKE_CROSSCOMPILING AND NOT KESTREL_SANITIZE)
  add_test(NAME interop_gcs_udp
           COMMAND ${CMAKE_COMMAND} -E env KESTREL_GCS_OUT=${CMAKE_CURRENT_BINARY_DIR}/out_gcs_udp
                   bash ${CMAKE_CURRENT_SOURCE_DIR}/run_interop.sh --script gcs_emulator.js $<TARGET_FILE:kestrel-sim>)
  set_tests_properties(interop_gcs_udp PROPERTIES LABELS interop SKIP_RETURN_CODE 77 TIMEOUT 180 RESOURCE_LOCK interop_node_modules)
endif()
