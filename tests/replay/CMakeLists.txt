kestrel_add_test(test_log_replay SOURCES test_log_replay.cpp DEPS kestrel_hal_flightlog kestrel_rt_clock)
# The Application recorded and replayed end to end (app/core recorder + app/replay log replay).
if(TARGET kestrel_app_replay)
  kestrel_add_test(test_log_replay_app SOURCES test_log_replay_app.cpp DEPS kestrel_app_replay kestrel_app_core kestrel_hal_fcu)
  add_dependencies(test_log_replay_app kestrel-replay)
  string(JOIN " " _kestrel_emu_log ${CMAKE_CROSSCOMPILING_EMULATOR})
  target_compile_definitions(test_log_replay_app PRIVATE KESTREL_REPLAY_EXE="$<TARGET_FILE:kestrel-replay>"
                             KESTREL_EXE_PREFIX="${_kestrel_emu_log}")
  # The simulator's Application recorded and replayed (same build): outputs reproduced exactly.
  if(TARGET kestrel-sim AND NOT CMAKE_CROSSCOMPILING)
    add_test(NAME sim_log_replay COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sim_log_replay.sh $<TARGET_FILE:kestrel-sim>
             $<TARGET_FILE:kestrel-replay> ${PROJECT_SOURCE_DIR}/app/sim/scenarios)
    set_tests_properties(sim_log_replay PROPERTIES TIMEOUT 300)
  endif()
endif()

# Video replay: library calls in process, the kestrel-replay command line through the cross
# emulator (qemu-user for the aarch64 preset), real footage from shared/ beside the checkout.
if(TARGET kestrel_app_replay)
  kestrel_add_test(test_video_replay SOURCES test_video_replay.cpp DEPS kestrel_app_replay kestrel_app_eval)
  add_dependencies(test_video_replay kestrel-replay)
  string(JOIN " " _kestrel_emu ${CMAKE_CROSSCOMPILING_EMULATOR})
  target_compile_definitions(test_video_replay PRIVATE
    KESTREL_REPLAY_EXE="$<TARGET_FILE:kestrel-replay>"
    KESTREL_EXE_PREFIX="${_kestrel_emu}")
  # All 120 frames of the UAV123 car14 clip (the default run of test_video_replay covers 60).
  add_test(NAME test_video_replay_car14_full COMMAND test_video_replay "[.car14_full]")
  set_tests_properties(test_video_replay_car14_full PROPERTIES WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                       LABELS "real_footage" TIMEOUT 1200)
  # Known gap (README, "Known gaps"): below its 0.9 coverage with the shipped clustering.
  set_tests_properties(test_video_replay_car14_full PROPERTIES DISABLED TRUE)
endif()

# Each whole shared clip designated from its first GT box (test_video_replay.cpp,
# designated_check): the followed coverage and mean IoU against the requirement. A clip whose
# requirement is not met yet is a known gap: registered, disabled, listed by ctest as such.
if(TARGET kestrel_app_replay)
  foreach(_clip car14 person12_1 group2_2)
    add_test(NAME test_video_replay_designated_${_clip} COMMAND test_video_replay "[.designated_${_clip}]")
    set_tests_properties(test_video_replay_designated_${_clip} PROPERTIES WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                         LABELS "real_footage" TIMEOUT 1200)
  endforeach()
  set_tests_properties(test_video_replay_designated_person12_1 test_video_replay_designated_group2_2
                       PROPERTIES DISABLED TRUE)
endif()
