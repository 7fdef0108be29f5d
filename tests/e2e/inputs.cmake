# Bad input on the command line and in files: each case fails with a non-zero
# exit and one message that names the option or file and the value (docs/inputs.md).

set(inputs ${CMAKE_CURRENT_BINARY_DIR}/inputs)
# Fixtures: a 3 x 3 m room (ASCII PGM) in two folders, a map named twice, a bad
# negate, an image whose header claims 10^10 pixels, and a directory.
set(room_pgm "P2\n60 60\n255\n")
string(REPEAT "0 " 60 wall_row)
string(REPEAT "254 " 58 free_cells)
string(REPEAT "0 ${free_cells}0\n" 58 free_rows)
string(APPEND room_pgm "${wall_row}\n${free_rows}${wall_row}\n")
set(room_yaml "image: room.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")
foreach(dir a b)
  file(WRITE ${inputs}/${dir}/room.pgm "${room_pgm}")
  file(WRITE ${inputs}/${dir}/room.yaml "${room_yaml}")
endforeach()
file(WRITE ${inputs}/a/other.yaml "${room_yaml}")
file(WRITE ${inputs}/a/negate.yaml "${room_yaml}negate: 2\n")
file(WRITE ${inputs}/huge/map.pgm "P5\n100000 100000\n255\n")
file(WRITE ${inputs}/huge/map.yaml "image: map.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")
file(MAKE_DIRECTORY ${inputs}/config_dir)

# comap_input_test(<name> FAIL|PASS <regex> <program> <args>...)
function(comap_input_test name outcome pattern program)
  if(outcome STREQUAL "FAIL")
    set(should_fail ON)
  else()
    set(should_fail OFF)
  endif()
  string(REPLACE ";" "|" cmd "$<TARGET_FILE:${program}>;${ARGN}")
  add_test(NAME cli.input.${name}
           COMMAND ${CMAKE_COMMAND} "-DCMD=${cmd}" "-DPATTERN=${pattern}" -DSHOULD_FAIL=${should_fail}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_output.cmake)
  set_tests_properties(cli.input.${name} PROPERTIES LABELS e2e)
endfunction()

set(seed_words "expected a seed: a whole number in \\[0, 18446744073709551615\\]")
comap_input_test(config_directory FAIL "config '${inputs}/config_dir': not a regular file \\(a directory\\)"
  comap eval --scene gibson-small:1 --planner greedy --config ${inputs}/config_dir)
comap_input_test(config_directory_in_a_service FAIL "config '${inputs}/config_dir': not a regular file"
  comap-sim --domain 225 --config ${inputs}/config_dir)
comap_input_test(negative_seed_demo FAIL "--seed: ${seed_words}, got '-5'" comap demo --seed -5)
comap_input_test(negative_seed_eval FAIL "--seed: ${seed_words}, got '-5'"
  comap eval --scene gibson-small:1 --planner greedy --seed -5)
comap_input_test(huge_seed_up FAIL "--seed: ${seed_words}, got '99999999999999999999' \\(more than 64 bits\\)"
  comap up --seed 99999999999999999999)
comap_input_test(negative_seed_sim FAIL "--seed: ${seed_words}, got '-5'" comap-sim --domain 225 --seed -5)
comap_input_test(huge_seed_planner FAIL "--seed: ${seed_words}, got '18446744073709551616' \\(more than 64 bits\\)"
  comap-planner --domain 225 --seed 18446744073709551616)
comap_input_test(negative_seed_override FAIL "override 'seed=-5' line 1: key 'seed' = '-5': expected a non-negative integer"
  comap eval --scene gibson-small:1 --planner greedy --set seed=-5)
comap_input_test(huge_scene_seed FAIL "scene 'gibson-small:99999999999999999999': ${seed_words}"
  comap eval --scene gibson-small:99999999999999999999 --planner greedy)
comap_input_test(duplicate_planner FAIL "--planner 'nearest,nearest': 'nearest' is given twice"
  comap eval --scene gibson-small:1 --planner nearest,nearest)
comap_input_test(empty_planner FAIL "--planner 'nearest,,greedy': an empty planner name"
  comap eval --scene gibson-small:1 --planner nearest,,greedy)
comap_input_test(scene_name_collision FAIL
  "scenes '${inputs}/a/room.yaml' and '${inputs}/b/room.yaml' are both named 'room'"
  comap eval --scene ${inputs}/a/room.yaml --scene ${inputs}/b/room.yaml --planner greedy)
comap_input_test(two_maps_in_one_folder PASS "\\| room Cov\\. \\(%\\) \\|.*\\| other Cov\\. \\(%\\) \\|"
  comap eval --scene ${inputs}/a/room.yaml --scene ${inputs}/a/other.yaml --planner greedy --robots 1
             --max-steps 5 --log-level warn --out ${CMAKE_CURRENT_BINARY_DIR}/two_maps)
comap_input_test(image_as_scene FAIL
  "scene '${inputs}/a/room.pgm': expected a ROS map_server .yaml file \\(next to its image\\) or a preset NAME\\[:SEED\\] \\(presets: gibson-small.*did you mean '${inputs}/a/room.yaml'"
  comap eval --scene ${inputs}/a/room.pgm --planner greedy)
comap_input_test(negate_two FAIL "map '${inputs}/a/negate.yaml': field 'negate' must be 0 or 1, got 2"
  comap eval --scene ${inputs}/a/negate.yaml --planner greedy)
comap_input_test(huge_image_header FAIL
  "image '${inputs}/huge/map.pgm' \\(100000 x 100000 pixels, 21 bytes\\) has more than the 100000000 pixels"
  comap-scene ${inputs}/huge/map.yaml --out ${CMAKE_CURRENT_BINARY_DIR}/huge.png)
comap_input_test(scene_depth_without_robots FAIL "--depth draws the first robot's view, but --robots is 0"
  comap-scene gibson-small:1 --robots 0 --depth ${CMAKE_CURRENT_BINARY_DIR}/depth.png
  --out ${CMAKE_CURRENT_BINARY_DIR}/scene.png)
comap_input_test(scene_seed_without_robots FAIL "--seed seeds the robots' spawns, but --robots is 0"
  comap-scene gibson-small:1 --robots 0 --seed 3 --out ${CMAKE_CURRENT_BINARY_DIR}/scene.png)
# CLI::Range lets NaN through: every comparison with it is false.
comap_input_test(nan_rate FAIL "--rate-hz: expected a finite number, got 'nan'" comap up --rate-hz nan)
comap_input_test(nan_wait FAIL "--wait: expected a finite number, got 'nan'" comap status --domain 226 --wait nan)
comap_input_test(nan_lockstep_timeout FAIL "--lockstep-timeout: expected a finite number, got 'nan'"
  comap-sim --domain 226 --lockstep-timeout nan)
comap_input_test(bad_max_steps FAIL "--max-steps: expected an integer >= 0, got 'many'"
  comap eval --scene gibson-small:1 --planner greedy --max-steps many)
comap_input_test(bad_health_every FAIL "--health-every: expected an integer >= 1, got '0'"
  comap-planner --domain 226 --health-every 0)
