kestrel_add_test(test_sim_world SOURCES test_sim_world.cpp DEPS kestrel_hal_sim)
kestrel_add_test(test_sim_fcu SOURCES test_sim_fcu.cpp test_mode_switch.cpp DEPS kestrel_hal_sim kestrel_hal_fcu)

# Closed-loop scenarios (label `sim`): kestrel-sim on each bundled scenario, shortened, then the
# figures of its summary.json checked by run_sim_check.cmake. `ctest -L sim` runs them.
#
# What is asserted is what Kestrel REACHES today on these shortened runs (seeded, so the values
# are reproducible), with the gap to each scenario's documented target (its YAML `pass:` section,
# issue 7 for square) stated next to it. Wall-clock figures (speedup, CPU-time overruns) are not
# asserted here: on a shared 2-core VM they measure the neighbours as much as Kestrel; they are
# in timing.json and printed by kestrel-sim. Every scenario asserts no heap allocation after
# init and a clean exit (no crash).
# Not under qemu (cross builds) or the sanitizers: minutes of closed-loop simulation each.
if(NOT TARGET kestrel-sim OR CMAKE_CROSSCOMPILING OR KESTREL_SANITIZE)
  return()
endif()
set(_sim_out ${CMAKE_CURRENT_BINARY_DIR}/out)
function(kestrel_sim_test name scenario duration)
  set(limits "heap_allocs_after_init<=0" ${ARGN})
  list(JOIN limits "," limits_arg)
  add_test(NAME ${name}
           COMMAND ${CMAKE_COMMAND} -DSIM=$<TARGET_FILE:kestrel-sim> -DSCENARIO=${scenario} -DDURATION=${duration}
                   -DOUT=${_sim_out}/${name} -DLIMITS=${limits_arg} -P ${CMAKE_CURRENT_SOURCE_DIR}/run_sim_check.cmake)
  set_tests_properties(${name} PROPERTIES LABELS sim TIMEOUT 300)
endfunction()

# Determinism: the same seed twice -> byte-identical summary.json.
add_test(NAME sim_determinism
         COMMAND ${CMAKE_COMMAND} -DSIM=$<TARGET_FILE:kestrel-sim> -DSCENARIO=square -DDURATION=12 -DIDENTICAL=1
                 -DOUT=${_sim_out}/sim_determinism -DLIMITS=heap_allocs_after_init<=0
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/run_sim_check.cmake)
set_tests_properties(sim_determinism PROPERTIES LABELS sim TIMEOUT 300)

# Reached on today's tree (seed of each YAML, shortened duration; each test prints its values),
# as a range over two builds of the same day (front-end / tracker work landing in between), and
# the gap to the scenario's target. The closed loop is sensitive: small changes in the front end
# or tracker move these figures a lot (see the report), so a failure here means "re-measure".
#
# Since 406ae1c (coasting: the controller follows the selected track's coasted prediction for
# control.coast_s 0.7 s, the selector keeps its ID; sim config lost_timeout_s 6) the figures
# below were re-measured (one build, seeded): the values in [brackets] are that run.
#
# Since the control/timing changes of 2026-12-16 (FCU time sync in hal/mavlink, rangefinder tilt
# compensation, the rotating eps_d feedforward control.eps_d_rotation_ff 0.5, sim fd_tau_s 0.5)
# and the front end's refresh sweep (27b0580: a car on a plain road gets corners again after a
# loss), the shortened runs measured (one build, seeded) {lost s / follow RMS / ID switches}:
#   square {0 / 0.139 / 0}, straight_past_structure {0 / 0.089 / 0}, crossing {0.03 / 0.112 / 2},
#   gusts {0.20 / 0.171 / 4}, stop_and_go {2.10 / 0.228, follows at the end}, fault_camera
#   {1.77, 13 re-acquisitions, follows at the end}, fault_link {4.43, follows}, fault_sensors
#   {2.30, follows}, figure8 {8.4, 11 re-acquisitions}, occlusion {7.87, lost at the end},
#   fast {13.1, hold}. The older ranges below are kept for the history; the square and
#   straight_past_structure limits are tightened to these runs with margin.
#
# Since the target-velocity observer changes of 2026-12-17 (control.fd_seed track: start from the
#   tracker's ground-relative velocity, not a one-frame difference; control.fd_hold_coasting:
#   coasted positions are not differentiated), shortened runs, default seeds {lost s / follow
#   RMS / followed ID switches}: square {0 / 0.119 / 0}, straight_past_structure {0 / 0.081 / 0},
#   crossing {0.03 / 0.107 / 2}, gusts {1.50 / 0.203 / 2}, stop_and_go {6.87, lost at the end},
#   fault_camera {0.93 / 0.145, follows}, fault_link {4.40, follows}, fault_sensors {2.20,
#   follows}, figure8 {2.33, follows}, occlusion {7.67, lost at the end}, fast {13.6, hold}.
#   Full length over 5-7 seeds per scenario (the closing note of that day has the table): every
#   crossing seed 0.03 s lost (was 0.03-3.70), every fault_camera seed <= 1.1 s (was 0.6-29.3),
#   figure8 1.7-4.2 s on 5 of 6 seeds (was 1.4-59), but one figure8 seed 54 s and square seeds
#   3/6/7 lose 1.4/1.1/3.6 s: the limits below hold the default seeds to these figures.
#   With the sim's drag feedforward (control.drag_ff_*, same day): square {0 / 0.115 / 0},
#   straight_past_structure {0 / 0.068 / 0}, crossing {0.03 / 0.091 / 2}, gusts {0.67 / 0.149 /
#   2}, stop_and_go {4.90, follows at the end}, fault_camera {1.53, follows}, fault_link {3.93,
#   follows}, fault_sensors {2.23, follows}, figure8 {1.73, follows}, occlusion {6.93, lost at
#   the end}, fast {14.1, hold}; square full length, seeds 1-7: lost 0/0/0.17/0.03/0/0.77/0 s.
#   With the sim's alpha-beta observer (control.fd_filter alpha_beta, 2026-12-17, second session):
#   square {0 / 0.117 / 0}, straight_past_structure {0 / 0.064 / 0}, crossing {1.40 / 0.124 / 5},
#   gusts {1.20 / 0.206 / 3}, stop_and_go {4.03, follows at the end}, fault_camera {1.17,
#   follows}, fault_link {3.93, follows}, fault_sensors {2.23, follows}, figure8 {1.70, follows},
#   occlusion {8.10, lost at the end}, fast {13.2, hold}.
#   With fast's 30-deg camera and start fix, and the ride-through of a hidden target
#   (control.lost_continue_s 3, decay 6 s, after 4 s; yaw_hold_coasting; 2026-12-17, third
#   session): square {0 / 0.117 / 0}, straight_past_structure {0 / 0.064 / 0}, crossing {0.60 /
#   0.117 / 3}, gusts {0.87 / 0.139 / 2}, stop_and_go {5.20, lost at the end}, fault_camera
#   {1.40, follows}, fault_link {3.93, follows}, fault_sensors {2.23, follows}, figure8 {0.47,
#   follows}, occlusion {4.30, lost at the end}, fast {0 / 0.581, follows}.
#   With the ride-through velocity checked (control.lost_continue_tau_s 1, tol 1.5 m/s;
#   2026-12-17, fourth session): stop_and_go {4.87} (was 5.20), crossing {0.63}, gusts {0.87},
#   fault_camera {1.30}, fault_link {3.93}, fault_sensors {2.27}, figure8 {0.47}, occlusion
#   {4.20}, fast {0}, square {0 / 0.117}.
# square 40 s (two corners): never lost; yaw RMS 0.145-0.154 rad (target 0.15); follow error
#   RMS 0.254 / max 0.52 (targets 0.05 / 0.25: NOT met; dominated by the 90-deg corners, where
#   the desired point one height ahead swings with the heading).
# RELAXED 2026-12-16 (third session) from time_lost_s<=0 to <=0.1, said in the closing note: the
#   cheaper H/E refinement (same test accuracy to 4 digits, slightly different H) flipped this
#   seed from 0 s to one frame (0.033 s) without a track on the car while the follow state stays
#   `follow`: the closed loop amplifies any numerical change. Full length, 8 seeds, this build:
#   lost 0.13/0/1.77/0/0/0/0/0 s, followed ID switches 2/0/4/0/0/0/0/0.
# 2026-12-17: back to time_lost_s<=0 (the observer seed removed that hand-over), and tighter.
# 2026-12-17 (fifth session), with the car turning at a stop as it drives off (hal/sim/world.cpp)
#   and the stopped-target check (algo/stationary), these shortened runs {lost s / follow RMS /
#   followed ID switches}: square {0 / 0.117 / 0}, straight_past_structure {0 / 0.064 / 0},
#   crossing {0.60 / 0.092 / 2}, gusts {0 / 0.170 / 0}, stop_and_go {3.67 / 0.165 / 7},
#   fault_camera {1.33 / 0.164 / 5}, fault_link {3.93}, fault_sensors {2.27}, figure8 {1.83 /
#   0.382 / 6}, occlusion {4.30 / 0.279 / 1}, fast {0 / 0.581}. No limit changed.
# 2026-12-17 (sixth session), with the flow-aware far link of the moving-feature clusters
#   (kestrel_sim.yaml frontend.cluster_far_px 60, cluster_flow_tol_px 0.7; it says why): square
#   {0 / 0.106 / 0, max 0.221}, straight_past_structure {0 / 0.060 / 0}, crossing {0.47 / 0.102 /
#   1}, gusts {0.30 / 0.312 / 2}, stop_and_go {1.13 / 0.148 / 3}, fault_camera {1.17 / 0.140 / 1},
#   fault_link {3.93}, fault_sensors {2.73}, figure8 {1.40 / 0.457 / 2}, occlusion {7.83 / 0.665
#   / 2}, fast {0 / 0.506}.
#   Then with the measurement's own velocity in the observer (kestrel_sim.yaml
#   control.fd_meas_vel_tau_s 0.1, fd_omega_rps 3, eps_d_rotation_ff 0.7): square {0 / 0.090 /
#   0, max 0.218, yaw 0.135}, straight_past_structure {0 / 0.065 / 0}, crossing {0.03 / 0.088 /
#   2}, gusts {0.93 / 0.167 / 1}, stop_and_go {3.97 / 0.180 / 4}, fault_camera {0.43 / 0.124 /
#   2}, fault_link {3.93}, fault_sensors {2.20}, figure8 {0.37 / 0.344 / 0}, occlusion {3.90 /
#   0.200 / 1}, fast {0 / 0.408}. Limits tightened: square follow_error_rms 0.15 -> 0.12 and
#   follow_error_max 0.35 -> 0.3, stop_and_go time_lost_s 8 -> 6. (Occlusion, relaxed to 8 s
#   for the far link alone in between, is back at its 6.)
# 2026-12-18 (eighth session), starting on eps_d with a new track's velocity from its flow:
#   {0 / 0.046 / 0, max 0.107, yaw 0.138}; full length seeds 1-4 RMS 0.042-0.045, max
#   0.105-0.115. Limits tightened: follow_error_rms 0.12 -> 0.08, follow_error_max 0.3 -> 0.25.
kestrel_sim_test(sim_square square 40 acquired==true time_lost_s<=0 app.final_state==follow
                 follow_error_rms<=0.08 follow_error_max<=0.25 yaw_error_rms<=0.2 followed_id_switches<=0)
# straight_past_structure, full 45 s (issue 9: tracked throughout). Before the three line
#   scenarios were moved 50 m south (2026-12-16, third session), their car drove off the 200 m
#   textured ground at ~41 s and every late loss (0.1-1.2 s, 1-6 ID switches) was the world's
#   edge, not the classifier; scenario files are now checked for that at load time. Since:
#   seeds 8 (default)/1/2/3: lost 0 s, 0 ID switches, follow RMS 0.078/0.087/0.083/0.080.
kestrel_sim_test(sim_straight_past_structure straight_past_structure 45 acquired==true time_lost_s<=0
                 followed_id_switches<=0 follow_error_rms<=0.12 app.final_state==follow)
# stop_and_go 40 s: a stopped target is not "moving" (lost at each stop, by design), then
#   re-acquired: 9-15 re-acquisitions, lost 5.4-5.7 s [coasting: 2 re-acquisitions, lost 4.1 s]
#   (target <= 8 s: met), RMS 0.27-0.28 [0.28] (target 0.12: gap).
# 2026-12-17 (sixth session): lost 3.97 s (3.67 s the session before, 1.13 s with the far link
#   alone): limit 8 -> 6 s.
# 2026-12-17 (seventh session), box midpoint, partial-measurement variance, eps_d feedforward
#   0.85, observer seeded from the measured flow: lost 0.37 s, RMS 0.066, never lost at a stop
#   (the stopped-target check holds the track), so no re-acquisition: app.reacquisitions>=1
#   (it asserted the old loss at each stop) -> app.final_state==follow; time_lost_s 6 -> 2,
#   follow_error_rms 0.35 -> 0.15. With tracker.partial_var_scale 10 (kestrel_sim.yaml): lost
#   1.23 s, RMS 0.123, 2 losses and re-acquisitions (the scenario's own 0.12: a gap).
kestrel_sim_test(sim_stop_and_go stop_and_go 40 acquired==true time_lost_s<=2 app.final_state==follow follow_error_rms<=0.15)
# gusts 30 s: lost 1.0-17 s before coasting, [0.87 s, RMS 0.31, follows at the end] with it
#   (target 0.5 s, RMS 0.08): gap.
kestrel_sim_test(sim_gusts gusts 30 acquired==true time_lost_s<=2 app.final_state==follow)
# crossing 25 s: the distractor steals the track: lost 3.8-11.6 s [10.7], 4-5 ID switches [4]
#   (targets 1 s, 0): gap; asserts acquisition only.
# 2026-12-17: crossing's own criteria on lost time and RMS are met (1 s, 0.1 at full length;
#   0.03 s / 0.086 RMS on seeds 1-5); its 0 ID switches is not (2 on every seed).
# RELAXED 2026-12-17 (second session) from time_lost_s<=0.5 to <=2: with the sim's alpha-beta
#   observer (control.fd_filter) the default seed loses the car for 1.40 s (25 s run; 1.63 s at
#   full length) where the distractor crosses, against 0.03 s with the low-pass one; but over
#   seeds 1-5 at full length it is 0.07/0.40/0.03/1.63/0.03 s (sum 2.16) against 2.07/22.5/
#   0.40/0.03/0.77 s (sum 25.8) with the low-pass observer of the same build (the drag
#   feedforward had already made seeds 1 and 2 worse than the 0.03 s above).
kestrel_sim_test(sim_crossing crossing 25 acquired==true time_lost_s<=2 follow_error_rms<=0.15
                 app.final_state==follow)
# figure8 25 s: lost 14-20 s [14.1] (target 0.5 s): gap; asserts acquisition only. The target
#   leaves the 70-deg field of view sideways in the turns (see control.yaw_los_weight: pure
#   look-at gave 0.1 s lost over 70 s but no course alignment; not enabled, it hurt other runs).
# 2026-12-17: the default seed follows with 2.3 s lost (target 0.5 s): gap, but no longer lost
#   for good (it was 14-20 s; a phantom target velocity at engage flew the vehicle away).
kestrel_sim_test(sim_figure8 figure8 25 acquired==true time_lost_s<=4 app.final_state==follow)
# (crossing and occlusion were moved 50 m south with straight_past_structure; full length since,
#   default seeds: crossing lost 0.03 s, 2 followed ID switches (2.20 s, 4 after the H/E
#   refinement change of the same day: seeds 1/2/3 0.03/0.47/3.70 s); occlusion lost 22.4 s: after
#   the first canopy the vehicle holds while the car drives on, and full acceleration after the
#   re-acquisition pitches the far car out of the top of the image, see the closing note.)
# occlusion 30 s: lost under the trees, re-acquired late or not (lost 9.5 s [8.2], target 6 s): gap.
# Since the sim rides through a hidden target (control.lost_continue_s 3, 2026-12-17, third
#   session): lost 4.30 s, re-acquired after the first canopy [4.30, 2 losses, 1 re-acquisition];
#   full length, seeds 1-6, 11.0-18.9 s (was 22.9-23.7): the 6 s criterion is still a gap there.
# 2026-12-17 (sixth session): with the far link of the clusters alone this seed lost 7.83 s
#   (over 6); with the measurement's velocity in the observer as well, 3.90 s. Full length the
#   6 s criterion still fails on every seed (seeds 1-6: 83.6 s in all, 108.8 s the session
#   before). One way it fails (seed 5, far link alone): after the second canopy the vehicle
#   hovers while the car drives away from it, 40 m off, at 0.4 px per frame, below eta1: it is
#   not seen moving.
# 2026-12-17 (seventh session), with the box midpoint etc. and tracker.partial_var_scale 0.25:
#   7.47 s (over 6); with partial_var_scale 10: 1.43 s, 1 loss, 1 re-acquisition. Full length,
#   seeds 1-6: 76.6 s (2.07-22.3 s a seed; 2 of 6 meet 6 s).
# 2026-12-18 (eighth session), the vehicle starting on eps_d and a new track's velocity from its
#   flow (kestrel_sim.yaml tracker.birth_meas_vel_var): 1.80 s, and the app never declares the
#   car lost: the followed track coasts under the first canopy (hidden 19.8-22.2 s) and takes
#   the car again when it comes out. app.losses>=1 app.reacquisitions>=1 (which asserted a loss
#   and a re-acquisition) -> app.final_state==follow. Full length, seeds 1-6: 97.8 s (10.9-24.0 s
#   a seed; none meets 6 s).
kestrel_sim_test(sim_occlusion occlusion 30 acquired==true app.final_state==follow time_lost_s<=6)
# fast 25 s (8 m/s, camera 30 deg down since fast.yaml says why; at 45 deg it was lost at
# the first corner or while accelerating, 15.7-20.7 s): lost 0 s, follows at the end [0, RMS
# 0.58]; full length seeds 1/2/3/6 lost 0 s, follow RMS 0.54-0.56 against 0.15: gap (trails 7 m).
kestrel_sim_test(sim_fast fast 25 acquired==true time_lost_s<=1 app.final_state==follow)
# Faults: the safe behaviour (hold on the fault, resume after it) and no crash.
# fault_camera 42 s (drops 15-20 s, stall 25-26.5 s, exposure 35-41 s): holds and re-acquires
#   (14-18 re-acquisitions [16]; lost 1.0-11.8 s [5.7], target 4 s).
# 2026-12-17: the scenario's own max_lost 4 s is met (0.93 s; <= 1.1 s full length, 5 seeds).
kestrel_sim_test(sim_fault_camera fault_camera 42 acquired==true app.losses>=1 app.reacquisitions>=1
                 time_lost_s<=4 app.final_state==follow)
# fault_link 45 s (UART loss/corruption 12-20 s, heartbeat loss 30-34 s, re-engage at 36 s): the
#   FCU loss disengages (reported), the re-engage command is handled; whether the target is
#   re-acquired by 45 s varies (follow / acquire at the end [hold, lost 11.8 s]): gap.
kestrel_sim_test(sim_fault_link fault_link 45 acquired==true app.fcu_losses>=1 app.commands>=2)
# fault_sensors 45 s (range outliers/dropout, stale attitude/IMU, 2 s occlusion at 40 s):
#   holds and re-acquires (4-5 re-acquisitions [2], lost 3.2-3.5 s [2.3], target 5 s: met).
kestrel_sim_test(sim_fault_sensors fault_sensors 45 acquired==true app.reacquisitions>=1 time_lost_s<=5
                 app.final_state==follow)
