# Runs a command and checks its exit code and its output (stdout and stderr together).
#   -DCMD=program|arg|...   the command, its words joined by '|' (a ';' would split it in add_test)
#   -DPATTERN=regex         what the output must contain
#   -DSHOULD_FAIL=ON|OFF    ON: the exit code must be non-zero; OFF: zero
string(REPLACE "|" ";" cmd "${CMD}")
execute_process(COMMAND ${cmd} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
set(output "${out}${err}")
if(SHOULD_FAIL AND rc EQUAL 0)
  message(FATAL_ERROR "expected a failure, got exit code 0 from: ${cmd}\n${output}")
elseif(NOT SHOULD_FAIL AND NOT rc EQUAL 0)
  message(FATAL_ERROR "expected success, got exit code ${rc} from: ${cmd}\n${output}")
endif()
if(NOT output MATCHES "${PATTERN}")
  message(FATAL_ERROR "output does not match '${PATTERN}' (exit code ${rc}) for: ${cmd}\n${output}")
endif()
