kestrel_add_test(test_eval SOURCES test_eval.cpp DEPS kestrel_app_eval)
add_dependencies(test_eval kestrel-eval)
target_compile_definitions(test_eval PRIVATE KESTREL_EVAL_EXE="$<TARGET_FILE:kestrel-eval>")
