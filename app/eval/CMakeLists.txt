# Tracking evaluation: CLEAR-MOT, IDF1 and single-target coverage (host tool, not firmware).
kestrel_add_module(kestrel_app_eval LAYER app SOURCES hungarian.cpp mot_metrics.cpp)
add_executable(kestrel-eval main_eval.cpp)
target_link_libraries(kestrel-eval PRIVATE kestrel_app_eval)
target_compile_options(kestrel-eval PRIVATE ${KESTREL_WARNINGS})
