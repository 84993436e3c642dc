include(GoogleTest)

add_executable(muons_planner_tests
  planner/point_cloud_io_test.cpp
  planner/terrain_map_test.cpp
  planner/terrain_assessment_test.cpp
  planner/parameters_test.cpp
  planner/planner_test.cpp
  planner/endpoints_test.cpp
  planner/capability_search_test.cpp
  planner/birrt_focus_test.cpp
  planner/keep_out_test.cpp
  planner/las_test.cpp
  planner/outliers_test.cpp
  planner/density_test.cpp
  planner/anytime_test.cpp
  planner/ta_criteria_test.cpp
  planner/paper_profile_test.cpp
  planner/vehicle_profile_test.cpp
  planner/vehicle_scale_test.cpp
  planner/region_assessment_test.cpp
  planner/geotiff_test.cpp
  planner/map_edit_test.cpp
  planner/terrain_map_update_test.cpp
  planner/tile_pages_test.cpp
  planner/map_file_test.cpp
  planner/column_grid_test.cpp
  planner/density_grid_test.cpp
)
target_link_libraries(muons_planner_tests PRIVATE muons_planner GTest::gtest_main Threads::Threads GDAL::GDAL)  # GDAL: the GeoTIFF tests write and read with it
# Real scanned maps (shared/realmaps beside the checkout); tests that need them skip when absent.
set(MUONS_REALMAPS_DIR "${CMAKE_SOURCE_DIR}/../shared/realmaps" CACHE PATH "Directory of the real scanned test maps")
target_compile_definitions(muons_planner_tests PRIVATE MUONS_REALMAPS_DIR="${MUONS_REALMAPS_DIR}"
  MUONS_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/planner/data"
  MUONS_FUZZ_REGRESSIONS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fuzz/regressions")
gtest_discover_tests(muons_planner_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# Not a test: the train screen behind TA's sparse-map choices (docs/VEHICLES.md).
add_executable(muons_vehicle_screen planner/vehicle_screen.cpp)
target_link_libraries(muons_vehicle_screen PRIVATE muons_planner GTest::gtest Threads::Threads)

# The command-line tools, end to end: generate a terrain, plan across it, check the JSON.
add_test(NAME cli.terrain_and_plan
         COMMAND ${CMAKE_COMMAND} -DTERRAIN=$<TARGET_FILE:muons-terrain> -DPLAN=$<TARGET_FILE:muons-plan>
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.cmake)

# The planning service end to end: each test starts a real muons-server on a free loopback port.
add_executable(muons_server_tests server/server_e2e_test.cpp server/map_update_test.cpp server/vehicle_cli_test.cpp)
target_link_libraries(muons_server_tests PRIVATE muons_planner muons_proto GTest::gtest_main Threads::Threads GDAL::GDAL)
target_compile_definitions(muons_server_tests PRIVATE MUONS_SERVER_BIN="$<TARGET_FILE:muons-server>"
                                                     MUONS_PLAN_BIN="$<TARGET_FILE:muons-plan>"
                                                     MUONS_CLIENT_BIN="$<TARGET_FILE:muons-client>"
                                                     MUONS_REALMAPS_DIR="${MUONS_REALMAPS_DIR}")
add_dependencies(muons_server_tests muons-server muons-plan muons-client)
gtest_discover_tests(muons_server_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# A client that knows nothing but server reflection (the way grpcurl works), in Python.
add_test(NAME server.reflection_only_client
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/server/reflection_client_test.py $<TARGET_FILE:muons-server>)
# muons-client and the Python example end to end, with TLS, a token and graceful shutdown.
add_test(NAME server.cli_client
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/server/cli_client_test.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
set_tests_properties(server.reflection_only_client server.cli_client PROPERTIES TIMEOUT 300)

# The simulation client's parts.
add_executable(muons_sim_tests sim/fractal_terrain_test.cpp sim/missions_test.cpp sim/virtual_lidar_test.cpp
  sim/husky_test.cpp sim/trial_e2e_test.cpp sim/campaign_test.cpp sim/capability_test.cpp sim/tls_test.cpp
  sim/dry_run_test.cpp sim/ground_truth_routes_test.cpp sim/trial_claims_test.cpp)
target_link_libraries(muons_sim_tests PRIVATE muons_sim GTest::gtest_main)
target_compile_definitions(muons_sim_tests PRIVATE MUONS_SERVER_BIN="$<TARGET_FILE:muons-server>")
add_dependencies(muons_sim_tests muons-server)
gtest_discover_tests(muons_sim_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
# Bad options: exit status 2 and the option named, never a silent default.
add_test(NAME sim.cli_input COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sim/cli_input_test.sh ${CMAKE_BINARY_DIR})
# Maps and missions bit-identical across thread counts, Embree ISAs and libm's FMA paths.
add_test(NAME sim.map_determinism COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sim/map_determinism_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(sim.map_determinism PROPERTIES TIMEOUT 600)
# Campaigns end to end: resume after kill -9, shards merged, parallel workers.
add_test(NAME sim.campaign_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sim/campaign_cli_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(sim.campaign_cli PROPERTIES TIMEOUT 600)
# The campaign report: statistics against independent references (the end-to-end part runs
# on the small results the campaign test leaves behind, when present).
add_test(NAME sim.report_statistics COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/sim/report_test.py)

# The planner installed and embedded by another project (find_package and pkg-config).
add_test(NAME library.install_and_embed COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/library/install_embed_test.sh
         ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
set_tests_properties(library.install_and_embed PROPERTIES TIMEOUT 600)
