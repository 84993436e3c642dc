# libFuzzer harnesses (configure with clang and -DMUONS_FUZZ=ON; scripts/fuzz.sh does it).
# One reader harness per point-cloud format, one for request conversion.
foreach(format Pcd Ply RawXyz Las)
  string(TOLOWER ${format} name)
  if(name STREQUAL "rawxyz")
    set(name xyz)
  endif()
  add_executable(fuzz_${name} fuzz_point_cloud.cpp)
  target_compile_definitions(fuzz_${name} PRIVATE MUONS_FUZZ_FORMAT=${format} MUONS_FUZZ_EXT="${name}")
  target_link_libraries(fuzz_${name} PRIVATE muons_planner)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
endforeach()

add_executable(fuzz_requests fuzz_requests.cpp)
target_link_libraries(fuzz_requests PRIVATE muons_server)
target_link_options(fuzz_requests PRIVATE -fsanitize=fuzzer)

# The seed corpus committed under tests/fuzz/corpus was written by this.
add_executable(make_seeds make_seeds.cpp)
target_link_libraries(make_seeds PRIVATE muons_server)
