kestrel_add_test(test_sim_world SOURCES test_sim_world.cpp DEPS kestrel_hal_sim)
kestrel_add_test(test_sim_fcu SOURCES test_sim_fcu.cpp test_mode_switch.cpp test_sim_designation.cpp DEPS kestrel_hal_sim kestrel_hal_fcu)

# Closed-loop scenarios (label `sim`): kestrel-sim on every bundled scenario at full length and
# its default seed, with the shipped configuration (no scenario may change a behaviour key). A
# test passes only when the scenario meets its own `pass:` criteria (kestrel-sim exit 0). The
# scenarios that do not yet are listed in app/sim/scenarios/known_gaps.txt: their test accepts
# exit 1, writes its figures to out/<test>/known_gap.txt (.ci/kestrel.sh prints them) and fails
# once the scenario meets its criteria, so the list stays true. Not under qemu or the
# sanitizers: a minute of closed-loop simulation each.
if(NOT TARGET kestrel-sim OR CMAKE_CROSSCOMPILING OR KESTREL_SANITIZE)
  return()
endif()
set(_sim_out ${CMAKE_CURRENT_BINARY_DIR}/out)
set(_scenarios ${PROJECT_SOURCE_DIR}/app/sim/scenarios)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_scenarios}/known_gaps.txt)

# known_gaps.txt: "scenario [seed ...]  # what is not met", one per line.
set(_gaps "")
file(STRINGS ${_scenarios}/known_gaps.txt _gap_lines)
foreach(line IN LISTS _gap_lines)
  string(REGEX REPLACE "#.*$" "" line "${line}")
  string(STRIP "${line}" line)
  if(line STREQUAL "")
    continue()
  endif()
  string(REGEX REPLACE "[ \t]+" ";" fields "${line}")
  list(GET fields 0 name)
  list(LENGTH fields n)
  if(n EQUAL 1)
    list(APPEND _gaps "${name}:*")
  else()
    list(SUBLIST fields 1 -1 seeds)
    foreach(sd IN LISTS seeds)
      list(APPEND _gaps "${name}:${sd}")
    endforeach()
  endif()
endforeach()

function(kestrel_sim_test name scenario)
  file(STRINGS ${_scenarios}/${scenario}.yaml seed_line REGEX "^seed: *[0-9]+")
  string(REGEX REPLACE "^seed: *([0-9]+).*$" "\\1" seed "${seed_line}")
  set(gap 0)
  if("${scenario}:*" IN_LIST _gaps OR "${scenario}:${seed}" IN_LIST _gaps)
    set(gap 1)
  endif()
  list(JOIN ARGN "," limits_arg)
  add_test(NAME ${name}
           COMMAND ${CMAKE_COMMAND} -DSIM=$<TARGET_FILE:kestrel-sim> -DSCENARIO=${scenario} -DKNOWN_GAP=${gap}
                   -DOUT=${_sim_out}/${name} -DLIMITS=${limits_arg} -P ${CMAKE_CURRENT_SOURCE_DIR}/run_sim_check.cmake)
  set_tests_properties(${name} PROPERTIES LABELS sim TIMEOUT 600)
endfunction()

# Determinism: the same seed twice -> byte-identical summary.json.
add_test(NAME sim_determinism
         COMMAND ${CMAKE_COMMAND} -DSIM=$<TARGET_FILE:kestrel-sim> -DSCENARIO=square -DDURATION=12 -DIDENTICAL=1
                 -DNO_CRITERIA=1 -DOUT=${_sim_out}/sim_determinism -DLIMITS=heap_allocs_after_init<=0
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/run_sim_check.cmake)
set_tests_properties(sim_determinism PROPERTIES LABELS sim TIMEOUT 300)

# Every bundled scenario. The fault scenarios also require the safe behaviour they exist for.
file(GLOB _scenario_files RELATIVE ${_scenarios} ${_scenarios}/*.yaml)
foreach(f IN LISTS _scenario_files)
  string(REGEX REPLACE "\\.yaml$" "" sc "${f}")
  set(extra heap_allocs_after_init<=0)
  if(sc STREQUAL "fault_camera")
    list(APPEND extra app.losses>=1 app.reacquisitions>=1 app.final_state==follow)
  elseif(sc STREQUAL "fault_link")
    list(APPEND extra app.fcu_losses>=1 app.commands>=2)
  elseif(sc STREQUAL "fault_sensors")
    list(APPEND extra app.reacquisitions>=1 app.final_state==follow)
  endif()
  kestrel_sim_test(sim_${sc} ${sc} ${extra})
endforeach()
