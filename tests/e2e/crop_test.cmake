# A floor plan larger than the paper's 48 m map, through `comap eval` and
# `comap demo` (over DDS): its map follows its extent by default; with a map
# size set it is refused; --crop keeps its central 47 m.
file(REMOVE_RECURSE "${OUT}")
file(MAKE_DIRECTORY "${OUT}")
# A 60 x 4 m corridor at 10 cm: an ASCII PGM (P2) inside a one-pixel wall.
set(w 600)
set(h 40)
string(REPEAT "254 " 598 inner)
set(pgm "P2\n${w} ${h}\n255\n")
string(REPEAT "0 " ${w} wall_row)
string(APPEND pgm "${wall_row}\n")
foreach(r RANGE 3 ${h})
  string(APPEND pgm "0 ${inner}0\n")
endforeach()
string(APPEND pgm "${wall_row}\n")
file(WRITE "${OUT}/corridor.pgm" "${pgm}")
file(WRITE "${OUT}/corridor.yaml" "image: corridor.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n")

function(area_of dir var)
  file(READ "${dir}/results.json" json)
  string(JSON area GET "${json}" episodes 0 scene_area_m2)
  string(JSON crop GET "${json}" config map crop)
  set(${var} ${area} PARENT_SCOPE)
  set(${var}_crop ${crop} PARENT_SCOPE)
endfunction()

set(common --scene "${OUT}/corridor.yaml" --planner greedy --max-steps 5 --log-level warn)
execute_process(COMMAND "${COMAP}" eval ${common} --out "${OUT}/whole" RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "comap eval on a 60 m floor plan failed (${rc}):\n${out}\n${err}")
endif()
area_of("${OUT}/whole" whole)

execute_process(COMMAND "${COMAP}" eval ${common} --set map.size_cells=480 --out "${OUT}/refused"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(rc EQUAL 0 OR NOT err MATCHES "corridor.yaml': free space spans 60 x 4 m, more than the 47 m a map of map.size_cells = 480 holds")
  message(FATAL_ERROR "comap eval with map.size_cells=480 took a 60 m plan (${rc}):\n${out}\n${err}")
endif()

execute_process(COMMAND "${COMAP}" eval ${common} --crop --out "${OUT}/cropped" RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "comap eval --crop failed (${rc}):\n${out}\n${err}")
endif()
area_of("${OUT}/cropped" cropped)

execute_process(COMMAND "${COMAP}" demo --scene "${OUT}/corridor.yaml" --crop --max-steps 5 --log-level warn
                        --out "${OUT}/demo" RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "comap demo --crop failed (${rc}):\n${out}\n${err}")
endif()
area_of("${OUT}/demo" demo)

# 59.8 m of corridor whole; cropped, the central 47 m less its end walls' cells: about 78 %.
string(REGEX REPLACE "\\..*" "" whole_int "${whole}")
string(REGEX REPLACE "\\..*" "" cropped_int "${cropped}")
math(EXPR percent "100 * ${cropped_int} / ${whole_int}")
if(percent LESS 70 OR percent GREATER 85 OR NOT whole_crop STREQUAL "OFF" OR NOT cropped_crop STREQUAL "ON"
   OR NOT demo STREQUAL cropped)
  message(FATAL_ERROR "explorable floor: whole ${whole} m² (crop ${whole_crop}), cropped ${cropped} m² "
                      "(crop ${cropped_crop}), demo over DDS ${demo} m²")
endif()
message(STATUS "explorable floor: whole ${whole} m², cropped ${cropped} m² (${percent} %), demo --crop over DDS ${demo} m²")
