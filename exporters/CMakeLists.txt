configure_file(${CMAKE_CURRENT_SOURCE_DIR}/worldsmith_version.h.in ${CMAKE_CURRENT_BINARY_DIR}/worldsmith_version.h @ONLY)
add_library(worldsmith_exporters files.cpp png.cpp landscape.cpp preview.cpp manifest.cpp gltf.cpp terrain_gltf.cpp road_files.cpp instance_files.cpp water_files.cpp)
target_include_directories(worldsmith_exporters PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(worldsmith_exporters PUBLIC worldsmith_mesh worldsmith_roads worldsmith_water worldsmith_scatter
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE PNG::PNG OpenSSL::Crypto TBB::tbb draco::draco meshoptimizer::meshoptimizer)
