# Planner benchmark: ingest, TA throughput, spatial-index peers and plan time per phase on a
# generated rough terrain. PCL's kd-tree is a peer here only, so its headers stay in this unit.
find_package(PCL 1.10 REQUIRED COMPONENTS common kdtree)
add_library(muons_bench_common STATIC missions.cpp)
target_link_libraries(muons_bench_common PUBLIC muons_planner)

add_executable(muons-bench-planner planner_bench.cpp index_peers.cpp)
target_link_libraries(muons-bench-planner PRIVATE muons_cli muons_bench_common ${PCL_LIBRARIES})
target_include_directories(muons-bench-planner SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})

if(MUONS_BUILD_TESTS)
  # Smoke run on a small terrain so the benchmark keeps building and running.
  add_test(NAME bench.planner_smoke
           COMMAND muons-bench-planner --size 45 --missions 3 --presets PS3,DoPC --index-queries 2000)
endif()

# The planning service against the in-process planner; starts its own muons-server.
add_executable(muons-bench-service service_bench.cpp)
target_link_libraries(muons-bench-service PRIVATE muons_cli muons_bench_common muons_proto)
target_compile_definitions(muons-bench-service PRIVATE MUONS_SERVER_BIN="$<TARGET_FILE:muons-server>")
add_dependencies(muons-bench-service muons-server)
add_executable(muons-bench-update update_bench.cpp)
target_link_libraries(muons-bench-update PRIVATE muons_cli muons_bench_common muons_proto)
target_compile_definitions(muons-bench-update PRIVATE MUONS_SERVER_BIN="$<TARGET_FILE:muons-server>")
add_dependencies(muons-bench-update muons-server)
if(MUONS_BUILD_TESTS)
  # The soak (bench/soak.py, 10 minutes for the figures in docs/BENCHMARKS.md), briefly.
  add_test(NAME bench.soak_smoke
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/soak.py ${CMAKE_BINARY_DIR} --seconds 20 --clients 4)
  add_test(NAME bench.service_smoke
           COMMAND muons-bench-service --size 40 --missions 3 --clients 2 --plans-per-client 2 --overload-clients 8 --overload-seconds 1)
  # A map too small for its 35 m missions is an error naming --size (it once divided by zero).
  add_test(NAME bench.service_small_map COMMAND muons-bench-service --size 30 --missions 3 --overload-clients 0)
  set_tests_properties(bench.service_small_map PROPERTIES
                       PASS_REGULAR_EXPRESSION "muons-bench-service: error: --size: a 35 m mission does not fit a 30 x 30 m map")
  # Live maps on a small site: the bench exits non-zero when plans on an update differ from the whole upload's.
  add_test(NAME bench.update_smoke COMMAND muons-bench-update --size 40 --scan-points 2000 --box 5)
endif()

# MUONS against OMPL on the same terrain assessment. OMPL's config gives variables only.
find_package(ompl REQUIRED)
add_executable(muons-bench-ompl ompl_bench.cpp)
target_include_directories(muons-bench-ompl SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
target_link_libraries(muons-bench-ompl PRIVATE muons_cli muons_bench_common ${OMPL_LIBRARIES})
if(MUONS_BUILD_TESTS)
  add_test(NAME bench.ompl_smoke COMMAND muons-bench-ompl --size 40 --missions 2 --budgets 0.05,0.1 --presets PS3)
endif()

# The simulator: Husky speed and whole-trial wall time; starts its own muons-server.
add_executable(muons-bench-sim sim_bench.cpp)
target_link_libraries(muons-bench-sim PRIVATE muons_sim muons_cli muons_bench_common)
target_compile_definitions(muons-bench-sim PRIVATE MUONS_SERVER_BIN="$<TARGET_FILE:muons-server>")
add_dependencies(muons-bench-sim muons-server)

# What bit-identical lidar maps cost: the exact cast against Embree alone, on the same rays.
add_executable(muons-bench-lidar lidar_bench.cpp)
target_link_libraries(muons-bench-lidar PRIVATE muons_sim muons_cli muons_bench_common embree)
if(MUONS_BUILD_TESTS)
  add_test(NAME bench.lidar_smoke COMMAND muons-bench-lidar --terrain T2 --scans 1)
endif()
