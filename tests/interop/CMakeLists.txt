# Interop with node-mavlink: interop_tool (Kestrel side) driven by run_interop.sh/interop.js.
# Skipped (exit 77) only when node is not installed.
add_executable(interop_tool interop_tool.cpp)
target_link_libraries(interop_tool PRIVATE kestrel_hal_mavlink)
target_compile_options(interop_tool PRIVATE ${KESTREL_WARNINGS})
add_test(NAME interop_mavlink
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_interop.sh ${CMAKE_CROSSCOMPILING_EMULATOR}
                 $<TARGET_FILE:interop_tool>)
set_tests_properties(interop_mavlink PROPERTIES LABELS interop SKIP_RETURN_CODE 77 TIMEOUT 300)
