# `cmake --install` into a prefix of its own, and the installed programs
# reading their own files under <prefix>/share/comap, not the source tree's:
# a demo over DDS runs from the prefix; an installed model or profile made
# unreadable is the one the error names.
file(REMOVE_RECURSE "${OUT}")
set(prefix "${OUT}/prefix")
execute_process(COMMAND "${CMAKE_COMMAND}" --install "${BUILD_DIR}" --prefix "${prefix}"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${rc}):\n${out}\n${err}")
endif()
foreach(f bin/comap bin/comap-sim bin/comap-mapping bin/comap-planner bin/comap-robot bin/comap-scene
          share/comap/profiles/loopback.xml share/comap/profiles/shm.xml share/comap/models/neuralcomapping.pt
          share/comap/models/ans-cen.pt share/comap/models/ans-decen.pt
          share/comap/models/README.md share/comap/config/default.yaml)
  if(NOT EXISTS "${prefix}/${f}")
    message(FATAL_ERROR "cmake --install left out ${f}")
  endif()
endforeach()

execute_process(COMMAND "${prefix}/bin/comap" status --help OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT out MATCHES "default: ${prefix}/share/comap/profiles/loopback.xml")
  message(FATAL_ERROR "the installed comap does not default to its own profile:\n${out}")
endif()

# The services from the prefix, with the installed profile and model.
execute_process(COMMAND "${prefix}/bin/comap" demo --scene gibson-small:1 --planner neural --max-steps 20
                        --out "${OUT}/demo" --log-level warn
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 240)
if(NOT rc EQUAL 0 OR NOT EXISTS "${OUT}/demo/results.json")
  message(FATAL_ERROR "comap demo from the prefix failed (${rc}):\n${out}\n${err}")
endif()

file(WRITE "${prefix}/share/comap/models/neuralcomapping.pt" "not a model")
execute_process(COMMAND "${prefix}/bin/comap" eval --scene gibson-small:1 --planner neural --out "${OUT}/eval"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(rc EQUAL 0 OR NOT err MATCHES "model file '${prefix}/share/comap/models/neuralcomapping.pt' is not a readable")
  message(FATAL_ERROR "the installed comap did not read its own model (${rc}):\n${out}\n${err}")
endif()

file(WRITE "${prefix}/share/comap/profiles/loopback.xml" "<not a profile")
execute_process(COMMAND "${prefix}/bin/comap" status --domain 230 --wait 0.2
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(rc EQUAL 0 OR NOT err MATCHES "DDS profile '${prefix}/share/comap/profiles/loopback.xml'")
  message(FATAL_ERROR "the installed comap did not read its own profile (${rc}):\n${out}\n${err}")
endif()
file(REMOVE_RECURSE "${OUT}")
