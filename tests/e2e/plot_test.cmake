# comap plot draws an evaluation's figures again from its results.json: a
# coverage figure per scene and the steps per bin, each as PNG and SVG.
# -DCOMAP=<comap binary> -DOUT=<scratch folder>
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
file(WRITE ${OUT}/results.json [=[
{"config": {"episode": {"robots": 3},
            "eval": {"suite": "real", "planners": ["greedy", "vorseg"], "scenes": ["small-house", "bookstore"]}},
 "episodes": [
  {"scene": "small-house", "scene_area_m2": 120.0, "planner": "greedy", "steps": 5, "coverage_curve": [0, 20, 45, 70, 90, 99]},
  {"scene": "small-house", "scene_area_m2": 120.0, "planner": "greedy", "steps": 4, "coverage_curve": [0, 30, 60, 85, 97]},
  {"scene": "small-house", "scene_area_m2": 120.0, "planner": "vorseg", "steps": 4, "coverage_curve": [0, 35, 65, 92, 99]},
  {"scene": "bookstore", "scene_area_m2": 200.0, "planner": "greedy", "steps": 6, "coverage_curve": [0, 10, 30, 50, 70, 90, 99]},
  {"scene": "bookstore", "scene_area_m2": 200.0, "planner": "vorseg", "steps": 5, "coverage_curve": [0, 15, 40, 65, 90, 99.5]}
 ]}
]=])
execute_process(COMMAND ${COMAP} plot ${OUT}/results.json --out ${OUT}/figures
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "comap plot failed (${rc}):\n${out}\n${err}")
endif()
foreach(f small-house__coverage bookstore__coverage real__steps)
  foreach(ext png svg)
    if(NOT EXISTS ${OUT}/figures/${f}.${ext})
      message(FATAL_ERROR "comap plot did not write figures/${f}.${ext}:\n${out}")
    endif()
    file(SIZE ${OUT}/figures/${f}.${ext} size)
    if(size LESS 5000)
      message(FATAL_ERROR "figures/${f}.${ext} has only ${size} bytes")
    endif()
  endforeach()
  if(NOT out MATCHES "wrote [^\n]*/${f}.png and .svg")
    message(FATAL_ERROR "comap plot did not report figures/${f}.png:\n${out}")
  endif()
endforeach()
file(READ ${OUT}/figures/real__steps.svg svg)
foreach(label greedy vorseg small-house bookstore)
  if(NOT svg MATCHES "${label}")
    message(FATAL_ERROR "real__steps.svg has no '${label}'")
  endif()
endforeach()
