add_executable(muons-client muons_client.cpp client.cpp assess_map.cpp update_map.cpp)
target_link_libraries(muons-client PRIVATE muons_proto muons_cli)
