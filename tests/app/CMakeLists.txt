kestrel_add_test(test_app SOURCES test_app_config.cpp test_application.cpp test_app_params.cpp test_service_watchdog.cpp test_recorder_writer.cpp
  DEPS kestrel_app_core kestrel_app_service kestrel_hal_fcu)
add_test(NAME kestrel_cli_errors COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/kestrel_cli_errors.sh $<TARGET_FILE:kestrel>
         ${PROJECT_SOURCE_DIR}/app/kestrel/kestrel.example.yaml)
string(JOIN " " _kestrel_emu ${CMAKE_CROSSCOMPILING_EMULATOR})
set_tests_properties(kestrel_cli_errors PROPERTIES ENVIRONMENT "KESTREL_EMULATOR=${_kestrel_emu}")
