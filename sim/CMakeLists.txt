# muons-sim: the simulation client. It talks to the planner only through muons-server's
# gRPC API; DART and Embree stay inside the few units that need them.
add_library(muons_sim STATIC
  src/fractal_terrain.cpp
  src/missions.cpp
  src/ground_truth_routes.cpp
  src/terrain_ray_caster.cpp
  src/virtual_lidar.cpp
  src/voxel_filter.cpp
  src/husky.cpp
  src/pure_pursuit.cpp
  src/drive.cpp
  src/dry_run.cpp
  src/capability.cpp
  src/world.cpp
  src/trial.cpp
  src/picture.cpp
  src/campaign.cpp
  src/trial_claims.cpp
  src/path_drive.cpp
)
target_include_directories(muons_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(muons_sim PUBLIC muons_planner muons_proto PRIVATE embree TBB::tbb)
find_package(DART 6.12 REQUIRED COMPONENTS collision-ode CONFIG)
target_link_libraries(muons_sim PRIVATE dart dart-collision-ode)

add_executable(muons-sim src/main.cpp)
target_link_libraries(muons-sim PRIVATE muons_sim muons_cli TBB::tbb)
