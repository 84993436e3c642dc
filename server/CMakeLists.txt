# muons-server: the planning service over gRPC. Built on the planner library; the library
# never depends on this.
add_library(muons_server STATIC
  src/durable_file.cpp
  src/map_store.cpp
  src/map_saver.cpp
  src/map_log.cpp
  src/profile_store.cpp
  src/plan_pool.cpp
  src/proto_convert.cpp
  src/reflection_service.cpp
  src/planning_service.cpp
  src/metrics.cpp
  src/request_log.cpp
  src/server_options.cpp
)
target_include_directories(muons_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(muons_server PUBLIC muons_planner muons_cli muons_proto muons_descriptors spdlog::spdlog
                                          prometheus-cpp::pull prometheus-cpp::core Threads::Threads)

add_executable(muons-server src/main.cpp)
target_link_libraries(muons-server PRIVATE muons_server)
