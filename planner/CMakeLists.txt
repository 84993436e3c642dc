# The planner library: point-cloud maps, terrain assessment (TA) and the three-phase
# MUONS planner. It knows nothing of gRPC or DART.
add_library(muons_planner
  src/point_cloud_io.cpp
  src/text_header.cpp
  src/pcd_reader.cpp
  src/ply_reader.cpp
  src/las_reader.cpp
  src/geotiff_reader.cpp
  src/geo_export.cpp
  src/tile_pages.cpp
  src/point_tiles.cpp
  src/column_grid.cpp
  src/density_grid.cpp
  src/surface_caster.cpp
  src/map_file.cpp
  src/map_ingest.cpp
  src/terrain_map.cpp
  src/terrain_map_update.cpp
  src/terrain_map_tiled.cpp
  src/map_edit.cpp
  src/vehicle_model.cpp
  src/keep_out.cpp
  src/terrain_assessor.cpp
  src/region_assessment.cpp
  src/canvas.cpp
  src/region_picture.cpp
  src/criteria/coverage.cpp
  src/criteria/obstacle.cpp
  src/criteria/roll.cpp
  src/criteria/pitch.cpp
  src/criteria/roughness.cpp
  src/criteria/clearance.cpp
  src/criteria/rough_climb.cpp
  src/criteria/ta_cost.cpp
  src/criteria/standard.cpp
  src/parameters.cpp
  src/vertex_grid.cpp
  src/bi_rrt.cpp
  src/rrt_star.cpp
  src/lto.cpp
  src/refine.cpp
  src/endpoints.cpp
  src/planner.cpp
  src/json_value.cpp
  src/vehicle_profile.cpp
  src/plan_json.cpp
  src/synthetic_terrain.cpp
)
add_library(muons::planner ALIAS muons_planner)
configure_file(cmake/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/muons/version.hpp @ONLY)
target_include_directories(muons_planner PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>
                                                $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
                                         PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(muons_planner PUBLIC Eigen3::Eigen
                                    PRIVATE embree TBB::tbb Threads::Threads ZLIB::ZLIB GDAL::GDAL)
set_target_properties(muons_planner PROPERTIES EXPORT_NAME planner POSITION_INDEPENDENT_CODE ON)

# `cmake --install`: the library, its public headers, a CMake package (find_package(muons
# CONFIG) -> muons::planner) and a pkg-config file (docs/LIBRARY.md).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS muons_planner EXPORT muonsTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/muons ${CMAKE_CURRENT_BINARY_DIR}/generated/muons DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(muons_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/muons)
install(EXPORT muonsTargets NAMESPACE muons:: DESTINATION ${muons_cmake_dir})
configure_package_config_file(cmake/muonsConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/muonsConfig.cmake
                              INSTALL_DESTINATION ${muons_cmake_dir})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/muonsConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/muonsConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/muonsConfigVersion.cmake
        DESTINATION ${muons_cmake_dir})
file(RELATIVE_PATH muons_pc_to_prefix /p/${CMAKE_INSTALL_LIBDIR}/pkgconfig /p)
configure_file(cmake/muons.pc.in ${CMAKE_CURRENT_BINARY_DIR}/muons.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/muons.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# Command-line parsing shared by the tools and the benchmarks.
add_library(muons_cli STATIC tools/cli_args.cpp)
target_include_directories(muons_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tools)
target_link_libraries(muons_cli PUBLIC muons_planner)

add_executable(muons-plan tools/muons_plan.cpp)
target_link_libraries(muons-plan PRIVATE muons_cli)

add_executable(muons-terrain tools/muons_terrain.cpp)
target_link_libraries(muons-terrain PRIVATE muons_cli)
