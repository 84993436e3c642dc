# A project of its own that embeds the muons planner, built against the installed package:
#   cmake -S examples/embed -B build-embed -DCMAKE_PREFIX_PATH=<muons install prefix>
cmake_minimum_required(VERSION 3.22)
project(muons_embed_example LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(muons 0.1 CONFIG REQUIRED)
add_executable(embed main.cpp)
target_link_libraries(embed PRIVATE muons::planner)
