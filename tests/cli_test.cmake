# End-to-end check of the command-line tools: muons-terrain writes a map, muons-plan plans
# across it with the default preset and writes JSON whose outcome is success.
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
execute_process(COMMAND ${TERRAIN} --out ${WORK}/t.pcd --size 40 --seed 3 --keep-clear -15,0 --keep-clear 15,0
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "muons-terrain failed: ${rc}")
endif()
execute_process(COMMAND ${PLAN} --map ${WORK}/t.pcd --start -15,0 --goal 15,0 --seed 5 --out ${WORK}/p.json
                RESULT_VARIABLE rc OUTPUT_VARIABLE out)
message("${out}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "muons-plan failed: ${rc}")
endif()
file(READ ${WORK}/p.json json)
string(JSON outcome GET "${json}" outcome)
string(JSON n LENGTH "${json}" waypoints)
if(NOT outcome STREQUAL "success" OR n LESS 2)
  message(FATAL_ERROR "unexpected plan: outcome ${outcome}, ${n} waypoints")
endif()
# Bad input: exit status 2 and a message naming the option.
execute_process(COMMAND ${PLAN} --map ${WORK}/t.pcd --start -15,0 --goal 15,0 --params PS99
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "--params: unknown parameter set")
  message(FATAL_ERROR "bad --params: status ${rc}, stderr: ${err}")
endif()
# A planning time beyond a day is refused (its deadline once overflowed the clock).
execute_process(COMMAND ${PLAN} --map ${WORK}/t.pcd --start -15,0 --goal 15,0 --time-budget 1e12
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "--time-budget: must be a finite number in \\[0, 86400\\]")
  message(FATAL_ERROR "--time-budget 1e12: status ${rc}, stderr: ${err}")
endif()
# Seeds are uint64: a negative one is refused (it used to wrap round to a huge seed unseen),
# the largest is taken and echoed back.
execute_process(COMMAND ${PLAN} --map ${WORK}/t.pcd --start -15,0 --goal 15,0 --seed -3
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "--seed: must be an integer in \\[0, 18446744073709551615\\], got '-3'")
  message(FATAL_ERROR "negative --seed: status ${rc}, stderr: ${err}")
endif()
execute_process(COMMAND ${PLAN} --map ${WORK}/t.pcd --start -15,0 --goal 15,0 --seed 18446744073709551615 --json
                RESULT_VARIABLE rc OUTPUT_VARIABLE out)
if(NOT rc EQUAL 0 OR NOT out MATCHES "\"seed\": 18446744073709551615")
  message(FATAL_ERROR "largest --seed: status ${rc}: ${out}")
endif()
execute_process(COMMAND ${TERRAIN} --out ${WORK}/bad.pcd --size 10 --mounds -5 RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "--mounds: must be in \\[0, 1000000\\], got -5")
  message(FATAL_ERROR "negative --mounds: status ${rc}, stderr: ${err}")
endif()
execute_process(COMMAND ${TERRAIN} --out ${WORK}/bad.pcd --size 10 --relief -2 RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "--relief: must be >= 0")
  message(FATAL_ERROR "negative --relief: status ${rc}, stderr: ${err}")
endif()
execute_process(COMMAND ${TERRAIN} --out ${WORK}/bad.pcd --size 10 --keep-clear 1,2,-3 RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "--keep-clear: radius must be >= 0")
  message(FATAL_ERROR "negative --keep-clear radius: status ${rc}, stderr: ${err}")
endif()
execute_process(COMMAND ${TERRAIN} --out ${WORK}/bad.pcd --size 10 --sample 12 RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "--sample: must be in \\(0, --size\\] m")
  message(FATAL_ERROR "--sample beyond --size: status ${rc}, stderr: ${err}")
endif()
# --sample 10 of a 20 m terrain at 0.5 m: 21 x 21 points (raw xyz: 12 bytes each).
execute_process(COMMAND ${TERRAIN} --out ${WORK}/part.xyz --size 20 --sample 10 --spacing 0.5 --seed 4 RESULT_VARIABLE rc)
file(SIZE ${WORK}/part.xyz part_bytes)
if(NOT rc EQUAL 0 OR NOT part_bytes EQUAL 5292)
  message(FATAL_ERROR "--sample 10 of 20 m: status ${rc}, ${part_bytes} bytes")
endif()
# Goal tolerance: a goal whose footprint hangs over the map's edge fails TA (exit 1); with a
# tolerance the plan ends on the nearest traversable pose and the JSON says why and where.
# The paper's profile has none; the default (husky) has 1 m.
execute_process(COMMAND ${PLAN} --map ${WORK}/t.pcd --start -15,0 --goal 19.95,0 --seed 5 --vehicle husky-paper
                RESULT_VARIABLE rc OUTPUT_VARIABLE out)
if(NOT rc EQUAL 1 OR NOT out MATCHES "goal_untraversable")
  message(FATAL_ERROR "goal over the edge without tolerance: status ${rc}: ${out}")
endif()
execute_process(COMMAND ${PLAN} --map ${WORK}/t.pcd --start -15,0 --goal 19.95,0 --seed 5
                RESULT_VARIABLE rc OUTPUT_VARIABLE out)
if(NOT rc EQUAL 0 OR NOT out MATCHES "success")
  message(FATAL_ERROR "goal over the edge with the default profile's 1 m tolerance: status ${rc}: ${out}")
endif()
execute_process(COMMAND ${PLAN} --map ${WORK}/t.pcd --start -15,0 --goal 19.95,0 --seed 5 --vehicle nosuch
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "--vehicle: .nosuch. is neither a built-in profile .husky, husky-paper.")
  message(FATAL_ERROR "unknown --vehicle: status ${rc}: ${err}")
endif()
execute_process(COMMAND ${PLAN} --map ${WORK}/t.pcd --start -15,0 --goal 19.95,0 --seed 5 --vehicle husky-paper --goal-tolerance 1.5
                        --out ${WORK}/tol.json RESULT_VARIABLE rc OUTPUT_VARIABLE out)
if(NOT rc EQUAL 0 OR NOT out MATCHES "goal        substituted")
  message(FATAL_ERROR "goal tolerance: status ${rc}: ${out}")
endif()
file(READ ${WORK}/tol.json json)
string(JSON reason GET "${json}" goal_assessment reason)
string(JSON sub_x GET "${json}" goal_substitute x)
if(NOT reason STREQUAL "hole" OR NOT sub_x LESS 19.95)
  message(FATAL_ERROR "goal tolerance JSON: reason ${reason}, substitute x ${sub_x}")
endif()
execute_process(COMMAND ${PLAN} --map ${WORK}/t.pcd --start -15,0 --goal 15,0 --goal-tolerance -1
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "--goal-tolerance")
  message(FATAL_ERROR "bad --goal-tolerance: status ${rc}, stderr: ${err}")
endif()
# --check-paths: the plan written above passes on its own map, with its TA along it (the same
# path_terrain its JSON carries); a path off the map's edge fails (exit 1); a file that is no
# path is bad input naming the line.
file(READ ${WORK}/p.json plan_json)
string(JSON planned_max GET "${plan_json}" path_terrain max_ta_cost)
execute_process(COMMAND ${PLAN} --map ${WORK}/t.pcd --check-paths ${WORK}/p.json --json
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "--check-paths of its own plan: status ${rc}: ${out} ${err}")
endif()
string(JSON checked_max GET "${out}" max_ta_cost)
string(JSON failing GET "${out}" failing_edges)
if(NOT failing EQUAL 0 OR checked_max GREATER 1 OR checked_max LESS 0)
  message(FATAL_ERROR "--check-paths of its own plan: ${out}")
endif()
# The plan's own figure and the check's agree to the JSON's six digits' worth (waypoint z
# comes back rounded; the walk is the same).
execute_process(COMMAND /usr/bin/python3 -c "import sys; a, b = map(float, sys.argv[1:]); sys.exit(abs(a - b) > 0.02)"
                ${planned_max} ${checked_max} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "--check-paths max TA cost ${checked_max} against the plan's ${planned_max}")
endif()
file(WRITE ${WORK}/off.jsonl "{\"key\": \"inside\", \"waypoints\": [[-15, 0], [-10, 0]]}\n{\"key\": \"off\", \"waypoints\": [[-15, 0], [25, 0]]}\n")
execute_process(COMMAND ${PLAN} --map ${WORK}/t.pcd --check-paths ${WORK}/off.jsonl
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 1 OR NOT out MATCHES "off: 1 edges fail TA \\([a-z_]+ 1\\)" OR NOT err MATCHES "2 paths checked, 1 fail TA")
  message(FATAL_ERROR "--check-paths off the map: status ${rc}: ${out} ${err}")
endif()
# ... and its JSON line counts that edge under its reason, none of it beside the pose.
execute_process(COMMAND ${PLAN} --map ${WORK}/t.pcd --check-paths ${WORK}/off.jsonl --json
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
string(REGEX MATCH "{\"key\": \"off\"[^\n]*" off_line "${out}")
string(JSON reasons ERROR_VARIABLE json_err LENGTH "${off_line}" failing_by)
string(JSON beside ERROR_VARIABLE json_err2 GET "${off_line}" failing_beside)
if(NOT rc EQUAL 1 OR NOT reasons EQUAL 1 OR NOT beside EQUAL 0)
  message(FATAL_ERROR "--check-paths --json off the map: status ${rc}: ${out} ${json_err} ${json_err2}")
endif()
file(WRITE ${WORK}/bad.jsonl "{\"key\": \"a\", \"waypoints\": [[-15, 0], [-10, 0]]}\n{\"key\": \"b\", \"waypoints\": [[-15, 0], [\"x\", 0]]}\n")
execute_process(COMMAND ${PLAN} --map ${WORK}/t.pcd --check-paths ${WORK}/bad.jsonl
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "bad.jsonl: line 2: a coordinate must be a finite number")
  message(FATAL_ERROR "--check-paths of a bad file: status ${rc}: ${err}")
endif()
execute_process(COMMAND ${PLAN} --map ${WORK}/t.pcd --check-paths ${WORK}/off.jsonl --start 0,0
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "--start: --check-paths checks given paths")
  message(FATAL_ERROR "--check-paths with --start: status ${rc}: ${err}")
endif()
