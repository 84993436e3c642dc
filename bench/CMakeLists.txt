# Planner benchmark: ingest, TA throughput, spatial-index peers and plan time per phase on a
# generated rough terrain. PCL's kd-tree is a peer here only, so its headers stay in this unit.
find_package(PCL 1.10 REQUIRED COMPONENTS common kdtree)
add_executable(muons-bench-planner planner_bench.cpp index_peers.cpp)
target_link_libraries(muons-bench-planner PRIVATE muons_cli ${PCL_LIBRARIES})
target_include_directories(muons-bench-planner SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})

if(MUONS_BUILD_TESTS)
  # Smoke run on a small terrain so the benchmark keeps building and running.
  add_test(NAME bench.planner_smoke
           COMMAND muons-bench-planner --size 45 --missions 3 --presets PS3,DoPC --index-queries 2000)
endif()
