# The planner library: point-cloud maps, terrain assessment (TA) and the three-phase
# MUONS planner. It knows nothing of gRPC or DART.
add_library(muons_planner
  src/point_cloud_io.cpp
  src/text_header.cpp
  src/pcd_reader.cpp
  src/ply_reader.cpp
  src/las_reader.cpp
  src/column_grid.cpp
  src/density_grid.cpp
  src/surface_caster.cpp
  src/terrain_map.cpp
  src/vehicle_model.cpp
  src/terrain_assessor.cpp
  src/parameters.cpp
  src/vertex_grid.cpp
  src/bi_rrt.cpp
  src/rrt_star.cpp
  src/lto.cpp
  src/refine.cpp
  src/planner.cpp
  src/plan_json.cpp
  src/synthetic_terrain.cpp
)
target_include_directories(muons_planner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                         PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(muons_planner PUBLIC Eigen3::Eigen
                                    PRIVATE embree TBB::tbb Threads::Threads)

# Command-line parsing shared by the tools and the benchmarks.
add_library(muons_cli STATIC tools/cli_args.cpp)
target_include_directories(muons_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tools)
target_link_libraries(muons_cli PUBLIC muons_planner)

add_executable(muons-plan tools/muons_plan.cpp)
target_link_libraries(muons-plan PRIVATE muons_cli)

add_executable(muons-terrain tools/muons_terrain.cpp)
target_link_libraries(muons-terrain PRIVATE muons_cli)
