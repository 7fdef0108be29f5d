# The comap command as a user runs it: the demo end to end, and its messages for bad input.
set(comap_cli $<TARGET_FILE:comap>)

add_test(NAME cli.demo_writes_results
  COMMAND ${CMAKE_COMMAND} -DCOMAP=${comap_cli} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/demo
          -P ${CMAKE_CURRENT_SOURCE_DIR}/demo_test.cmake)
add_test(NAME cli.demo_output_leads_with_what_matters
  COMMAND ${CMAKE_COMMAND} -DCOMAP=${comap_cli} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/demo_output
          -P ${CMAKE_CURRENT_SOURCE_DIR}/demo_output_test.cmake)

# A newcomer's first questions: what are the defaults, which names are valid, which build is this.
set(comap_bin $<TARGET_FILE_DIR:comap>)
add_test(NAME cli.help_shows_defaults_and_names
  COMMAND ${CMAKE_COMMAND} -DBIN=${comap_bin} -P ${CMAKE_CURRENT_SOURCE_DIR}/help_test.cmake)
add_test(NAME cli.version_of_every_program
  COMMAND ${CMAKE_COMMAND} -DBIN=${comap_bin} -DVERSION=${PROJECT_VERSION}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/version_test.cmake)
add_test(NAME cli.build_info_outside_git_is_unknown
  COMMAND ${CMAKE_COMMAND} -DSCRIPT=${PROJECT_SOURCE_DIR}/cmake/ComapBuildInfo.cmake -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DWORK=${CMAKE_CURRENT_BINARY_DIR}/build_info -P ${CMAKE_CURRENT_SOURCE_DIR}/build_info_test.cmake)
set_tests_properties(cli.demo_output_leads_with_what_matters cli.help_shows_defaults_and_names
  cli.version_of_every_program cli.build_info_outside_git_is_unknown PROPERTIES LABELS e2e)

add_test(NAME cli.large_floor_plan_fits_or_crops
  COMMAND ${CMAKE_COMMAND} -DCOMAP=${comap_cli} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/crop
          -P ${CMAKE_CURRENT_SOURCE_DIR}/crop_test.cmake)
set_tests_properties(cli.large_floor_plan_fits_or_crops PROPERTIES LABELS e2e)

add_test(NAME cli.installed_programs_read_their_own_files
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/install
          -P ${CMAKE_CURRENT_SOURCE_DIR}/install_test.cmake)
set_tests_properties(cli.installed_programs_read_their_own_files PROPERTIES LABELS e2e)

function(comap_cli_error name pattern)
  add_test(NAME cli.${name} COMMAND ${comap_cli} ${ARGN})
  set_tests_properties(cli.${name} PROPERTIES PASS_REGULAR_EXPRESSION "${pattern}" LABELS e2e)
endfunction()
comap_cli_error(unknown_planner "unknown global planner 'oracle' \\(valid: nearest, greedy, vorseg, mtsp, coscan, neural, ans-cen, ans-decen\\)"
  eval --scene gibson-small:1 --planner greedy,oracle)
comap_cli_error(neural_missing_model "model file '/nonexistent/x.pt' does not exist; expected an actor model written by comap"
  eval --scene gibson-small:1 --planner neural --set planning.neural_model=/nonexistent/x.pt --out ${CMAKE_CURRENT_BINARY_DIR}/neural_missing)
# After a classic planner on the list, too: the model is loaded before any episode runs (no "1/2" progress line first).
comap_cli_error(neural_missing_model_fails_first "1 job\\(s\\)\ncomap: model file '/nonexistent/x.pt' does not exist"
  eval --scene gibson-small:1 --planner coscan,neural --set planning.neural_model=/nonexistent/x.pt
  --out ${CMAKE_CURRENT_BINARY_DIR}/neural_missing_first)
comap_cli_error(ans_missing_model "ANS model file '/nonexistent/a.pt' does not exist; expected an ANS model written by comap train"
  eval --scene gibson-small:1 --planner ans-cen --set planning.ans_model=/nonexistent/a.pt --out ${CMAKE_CURRENT_BINARY_DIR}/ans_missing)
comap_cli_error(ans_decen_missing_model "ANS model file '/nonexistent/d.pt' does not exist; expected an ANS model written by comap train"
  eval --scene gibson-small:1 --planner ans-decen --set planning.ans_decen_model=/nonexistent/d.pt
  --out ${CMAKE_CURRENT_BINARY_DIR}/ans_decen_missing)
# Each robot on its own map: the services, which fuse every robot's frames, refuse it before starting.
comap_cli_error(ans_decen_over_services "--planner ans-decen: it plans each robot alone on the map it builds itself.*run it in process"
  demo --planner ans-decen --set planning.ans_decen_model=${PROJECT_SOURCE_DIR}/models/ans-cen.pt
  --out ${CMAKE_CURRENT_BINARY_DIR}/ans_decen_services)
comap_cli_error(train_resume_without_run "config '/nonexistent/run/config.yaml': cannot open the file"
  train --resume /nonexistent/run)
comap_cli_error(train_out_and_resume "--out excludes --resume" train --out a --resume b)
comap_cli_error(unknown_scene "unknown scene preset 'gibson-huge' \\(valid: gibson-small"
  eval --scene gibson-huge:1 --planner greedy)
comap_cli_error(unreadable_scene "scene file '/nonexistent/map.yaml': no such file"
  eval --scene /nonexistent/map.yaml --planner greedy)
comap_cli_error(zero_robots "--robots: Value 0 not in range"
  eval --scene gibson-small:1 --planner greedy --robots 0)
comap_cli_error(bad_override "key 'planning.global_period_steps' = '-3': expected an integer in \\[1, 10000\\]"
  eval --scene gibson-small:1 --planner greedy --set planning.global_period_steps=-3)
# comap plot: the figures from a results.json, and one clear error per bad input.
add_test(NAME cli.plot_draws_figures
  COMMAND ${CMAKE_COMMAND} -DCOMAP=${comap_cli} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/plot
          -P ${CMAKE_CURRENT_SOURCE_DIR}/plot_test.cmake)
set_tests_properties(cli.plot_draws_figures PROPERTIES LABELS e2e)
set(plot_inputs ${CMAKE_CURRENT_BINARY_DIR}/plot_inputs)
file(WRITE ${plot_inputs}/empty.json "")
file(WRITE ${plot_inputs}/malformed.json "{\"episodes\": [{\"scene\": ")
file(WRITE ${plot_inputs}/no_mtsp.json [=[
{"config": {"eval": {"planners": ["greedy", "mtsp"]}},
 "episodes": [{"scene": "s", "scene_area_m2": 10, "planner": "greedy", "steps": 2, "coverage_curve": [0, 50, 99]}]}
]=])
comap_cli_error(plot_missing_file "results file '/nonexistent/results.json': cannot open \\(No such file or directory\\)"
  plot /nonexistent/results.json --out ${plot_inputs}/out)
comap_cli_error(plot_empty_file "results file '[^']*empty.json': empty file" plot ${plot_inputs}/empty.json --out ${plot_inputs}/out)
comap_cli_error(plot_malformed_file "results file '[^']*malformed.json': not JSON \\(.*parse error"
  plot ${plot_inputs}/malformed.json --out ${plot_inputs}/out)
comap_cli_error(plot_planner_without_episodes "results file '[^']*no_mtsp.json': planner 'mtsp' has no episodes"
  plot ${plot_inputs}/no_mtsp.json --out ${plot_inputs}/out)
comap_cli_error(plot_without_files "files is required" plot)
file(WRITE ${plot_inputs}/a/results.json [=[
{"episodes": [{"scene": "s", "scene_area_m2": 10, "planner": "greedy", "steps": 2, "coverage_curve": [0, 50, 99]}]}
]=])
file(COPY ${plot_inputs}/a/results.json DESTINATION ${plot_inputs}/b)
comap_cli_error(plot_same_figure_twice "'[^']*b/results.json' and '[^']*a/results.json' both draw 's__coverage'"
  plot ${plot_inputs}/a/results.json ${plot_inputs}/b/results.json --out ${plot_inputs}/out)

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
comap_program_error(robot_process_long_id comap-robot "--id: robot id 'r+\\.\\.\\.' has 65 characters, at most 64 are allowed"
  --domain 224 --id ${long_id})
comap_program_error(robot_process_odd_id comap-robot "--id: robot id 'scout 1' has a character other than a letter"
  --domain 224 --id "scout 1")
# The same id rule in `comap robot add|remove`, before anything is sent (a 300-character id once ended the simulator).
string(REPEAT "x" 300 huge_id)
comap_cli_error(robot_add_huge_id "--id: robot id 'x+\\.\\.\\.' has 300 characters, at most 64 are allowed"
  robot add --domain 222 --id ${huge_id} --timeout 1)
comap_cli_error(robot_add_odd_near "--near: robot id 'a/b' has a character other than a letter"
  robot add --domain 222 --near a/b --timeout 1)
comap_cli_error(robot_remove_odd_id "robot remove: robot id 'a b' has a character other than a letter"
  robot remove --domain 222 "a b" --timeout 1)
comap_program_error(robot_process_as_sim comap-robot "--source 'sim' is the simulator's own robots'"
  --domain 224 --id scout --source sim)
include(${CMAKE_CURRENT_SOURCE_DIR}/inputs.cmake)

# The config's seed is the run's seed unless --seed is given (its default of 1 used to overwrite it).
add_test(NAME cli.config_seed_is_the_runs_seed
  COMMAND ${comap_cli} demo --inproc --set seed=7 --max-steps 3 --out ${CMAKE_CURRENT_BINARY_DIR}/config_seed)
set_tests_properties(cli.config_seed_is_the_runs_seed PROPERTIES PASS_REGULAR_EXPRESSION "with the coscan planner \\(seed 7\\)"
  LABELS e2e)
add_test(NAME cli.seed_option_wins_over_the_config
  COMMAND ${comap_cli} demo --inproc --set seed=7 --seed 3 --max-steps 3 --out ${CMAKE_CURRENT_BINARY_DIR}/seed_option)
set_tests_properties(cli.seed_option_wins_over_the_config PROPERTIES PASS_REGULAR_EXPRESSION "with the coscan planner \\(seed 3\\)"
  LABELS e2e)
