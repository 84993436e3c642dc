# muons-sim: the simulation client. It talks to the planner only through muons-server's
# gRPC API; DART and PCL stay inside the few units that need them.
add_library(muons_sim STATIC
  src/fractal_terrain.cpp
  src/missions.cpp
  src/virtual_lidar.cpp
  src/voxel_filter.cpp
  src/husky.cpp
  src/pure_pursuit.cpp
  src/drive.cpp
)
target_include_directories(muons_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(muons_sim PUBLIC muons_planner PRIVATE embree TBB::tbb)
find_package(PCL 1.10 REQUIRED COMPONENTS common filters)
target_include_directories(muons_sim SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(muons_sim PRIVATE ${PCL_LIBRARIES})
find_package(DART 6.12 REQUIRED COMPONENTS collision-ode CONFIG)
target_link_libraries(muons_sim PRIVATE dart dart-collision-ode)
