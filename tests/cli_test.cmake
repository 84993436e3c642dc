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
