kestrel_add_test(test_eval SOURCES test_eval.cpp DEPS kestrel_app_eval)
add_dependencies(test_eval kestrel-eval)
string(JOIN " " _kestrel_emu ${CMAKE_CROSSCOMPILING_EMULATOR})
target_compile_definitions(test_eval PRIVATE KESTREL_EVAL_EXE="$<TARGET_FILE:kestrel-eval>" KESTREL_EXE_PREFIX="${_kestrel_emu}")
