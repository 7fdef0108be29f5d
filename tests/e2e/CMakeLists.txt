# The comap command as a user runs it: the demo end to end, and its messages for bad input.
set(comap_cli $<TARGET_FILE:comap>)

add_test(NAME cli.demo_writes_results
  COMMAND ${CMAKE_COMMAND} -DCOMAP=${comap_cli} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/demo
          -P ${CMAKE_CURRENT_SOURCE_DIR}/demo_test.cmake)
add_test(NAME cli.large_floor_plan_fits_or_crops
  COMMAND ${CMAKE_COMMAND} -DCOMAP=${comap_cli} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/crop
          -P ${CMAKE_CURRENT_SOURCE_DIR}/crop_test.cmake)
set_tests_properties(cli.large_floor_plan_fits_or_crops PROPERTIES LABELS e2e)

function(comap_cli_error name pattern)
  add_test(NAME cli.${name} COMMAND ${comap_cli} ${ARGN})
  set_tests_properties(cli.${name} PROPERTIES PASS_REGULAR_EXPRESSION "${pattern}" LABELS e2e)
endfunction()
comap_cli_error(unknown_planner "unknown global planner 'oracle' \\(valid: nearest, greedy, vorseg, mtsp, coscan\\)"
  eval --scene gibson-small:1 --planner greedy,oracle)
comap_cli_error(unknown_scene "unknown scene preset 'gibson-huge' \\(valid: gibson-small"
  eval --scene gibson-huge:1 --planner greedy)
comap_cli_error(unreadable_scene "scene file '/nonexistent/map.yaml': no such file"
  eval --scene /nonexistent/map.yaml --planner greedy)
comap_cli_error(zero_robots "--robots: Value 0 not in range"
  eval --scene gibson-small:1 --planner greedy --robots 0)
comap_cli_error(bad_override "key 'planning.global_period_steps' = '-3': expected an integer in \\[1, 10000\\]"
  eval --scene gibson-small:1 --planner greedy --set planning.global_period_steps=-3)
# The DDS subcommands on domains no test uses (integration tests draw 1..200): nothing answers there.
comap_cli_error(robot_add_without_simulator "no simulator on DDS domain 221 \\(waited 1 s; is `comap up` running\\?\\)"
  robot add --domain 221 --timeout 1)
comap_cli_error(robot_bad_pose "--pose takes x,y,theta: three finite numbers"
  robot add --domain 222 --pose 1,2 --timeout 1)
comap_cli_error(status_of_an_empty_domain "services seen: 0.*no episode.*robots alive: 0"
  status --domain 223 --wait 0.5)

# A robot's own process refuses what would make it another robot's twin, before it joins DDS.
function(comap_program_error name program pattern)
  add_test(NAME cli.${name} COMMAND $<TARGET_FILE:${program}> ${ARGN})
  set_tests_properties(cli.${name} PROPERTIES PASS_REGULAR_EXPRESSION "${pattern}" LABELS e2e)
endfunction()
comap_program_error(robot_process_without_id comap-robot "--id is required" --domain 224)
string(REPEAT "r" 65 long_id)
comap_program_error(robot_process_long_id comap-robot "--id: robot id longer than 64 characters" --domain 224 --id ${long_id})
comap_program_error(robot_process_as_sim comap-robot "--source 'sim' is the simulator's own robots'"
  --domain 224 --id scout --source sim)
