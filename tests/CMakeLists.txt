include(GoogleTest)

add_executable(muons_planner_tests
  planner/point_cloud_io_test.cpp
  planner/terrain_map_test.cpp
  planner/terrain_assessment_test.cpp
  planner/parameters_test.cpp
  planner/planner_test.cpp
)
target_link_libraries(muons_planner_tests PRIVATE muons_planner GTest::gtest_main Threads::Threads)
# Real scanned maps (shared/realmaps beside the checkout); tests that need them skip when absent.
set(MUONS_REALMAPS_DIR "${CMAKE_SOURCE_DIR}/../shared/realmaps" CACHE PATH "Directory of the real scanned test maps")
target_compile_definitions(muons_planner_tests PRIVATE MUONS_REALMAPS_DIR="${MUONS_REALMAPS_DIR}")
gtest_discover_tests(muons_planner_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# The command-line tools, end to end: generate a terrain, plan across it, check the JSON.
add_test(NAME cli.terrain_and_plan
         COMMAND ${CMAKE_COMMAND} -DTERRAIN=$<TARGET_FILE:muons-terrain> -DPLAN=$<TARGET_FILE:muons-plan>
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.cmake)
