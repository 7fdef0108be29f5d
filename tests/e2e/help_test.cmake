# The help of every comap command and service shows each option's default and,
# where an option takes a name, the valid names.
#   cmake -DBIN=<build/bin> -P help_test.cmake
# An option may go without "=default" only where it has no value until given
# (listed below); then its description says what happens without it.
cmake_minimum_required(VERSION 3.22)  # policies of this project in script mode (IN_LIST, ...)
set(no_default --config --profile --id --near --pose --state --depth --suite --scene)

# check_help(<what> <command...> NAMES <text that must appear>...)
function(check_help what)
  cmake_parse_arguments(ARG "" "" "COMMAND;NAMES" ${ARGN})
  execute_process(COMMAND ${ARG_COMMAND} --help RESULT_VARIABLE rc OUTPUT_VARIABLE help ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} --help failed (${rc}):\n${help}${err}")
  endif()
  string(REPLACE "\n" ";" lines "${help}")
  set(options 0)
  foreach(line IN LISTS lines)
    # "  --name TYPE[:check][=default] ...": an option that takes a value.
    if(line MATCHES "^  (-[a-zA-Z],)?(--[a-z-]+) [A-Z]+([:= ]|$)")
      math(EXPR options "${options} + 1")
      set(name "${CMAKE_MATCH_2}")
      # The default sits in the option's column, which ends at the first double space.
      if(NOT line MATCHES "^  [^ ]+ ([^ ]| [^ ])*=" AND NOT line MATCHES " REQUIRED" AND NOT name IN_LIST no_default)
        message(FATAL_ERROR "${what} --help shows no default for ${name}:\n${line}\n\n${help}")
      endif()
    endif()
  endforeach()
  if(options EQUAL 0)
    message(FATAL_ERROR "${what} --help lists no option that takes a value:\n${help}")
  endif()
  foreach(text IN LISTS ARG_NAMES)
    string(FIND "${help}" "${text}" at)
    if(at EQUAL -1)
      message(FATAL_ERROR "${what} --help does not say '${text}':\n${help}")
    endif()
  endforeach()
endfunction()

set(planners "nearest, greedy, vorseg, mtsp, coscan, neural")
set(local_planners "fmm, ompl")
set(scenes "gibson-small, gibson-middle, gibson-large, mp3d-small, mp3d-middle, mp3d-large")
set(log_levels "trace, debug, info, warn, error or off")
set(c ${BIN}/comap)

check_help("comap demo" COMMAND ${c} demo NAMES ${planners} ${scenes} ${log_levels}
           "--seed UINT:SEED=1" "--out TEXT=out/demo" "--scene TEXT=gibson-large:1" "--planner TEXT=coscan"
           "--max-steps INT:INT>=0=0" "=a free one in 201..219")
check_help("comap eval" COMMAND ${c} eval NAMES ${planners} ${local_planners} ${scenes} "gibson-like, mp3d-like or real"
           "--robots INT:INT in [1 - 256]=3" "--local-planner TEXT=fmm" "--out TEXT=out/eval")
check_help("comap up" COMMAND ${c} up NAMES ${planners} ${local_planners} ${scenes} "{lockstep,realtime}=" "--domain UINT")
check_help("comap robot add" COMMAND ${c} robot add NAMES "--timeout FLOAT:FINITE:FLOAT in [0.1 - 600]=10")
check_help("comap robot remove" COMMAND ${c} robot remove NAMES "--timeout FLOAT:FINITE:FLOAT in [0.1 - 600]=10")
check_help("comap status" COMMAND ${c} status NAMES "--wait FLOAT:FINITE:FLOAT in [0.1 - 600]=1.5" "--domain UINT")
check_help("comap-sim" COMMAND ${BIN}/comap-sim NAMES ${scenes} "{lockstep,realtime}=lockstep" "--rate-hz")
check_help("comap-mapping" COMMAND ${BIN}/comap-mapping NAMES "--snapshot-every")
check_help("comap-planner" COMMAND ${BIN}/comap-planner NAMES ${planners} ${local_planners} "--planner TEXT=coscan")
check_help("comap-robot" COMMAND ${BIN}/comap-robot NAMES "--health-every")
check_help("comap-scene" COMMAND ${BIN}/comap-scene NAMES ${scenes} "--out TEXT=scene.png")
message(STATUS "every --help shows its defaults and names")
