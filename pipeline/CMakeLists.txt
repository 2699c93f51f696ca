# The embedded default world: examples/default.json compiled in as a string.
set(DEFAULT_WORLD_JSON ${PROJECT_SOURCE_DIR}/examples/default.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${DEFAULT_WORLD_JSON})
file(READ ${DEFAULT_WORLD_JSON} WORLDSMITH_DEFAULT_WORLD)
configure_file(default_world.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/default_world.cpp @ONLY)

add_library(worldsmith_pipeline spec.cpp spec_docs.cpp log.cpp build.cpp terrain_meshes.cpp road_network.cpp scatter_stage.cpp mesh_command.cpp qa_command.cpp view_command.cpp tile_jobs.cpp slurm_submit.cpp ${CMAKE_CURRENT_BINARY_DIR}/default_world.cpp)
target_link_libraries(worldsmith_pipeline
  PUBLIC worldsmith_mesh worldsmith_terrain worldsmith_roads worldsmith_water worldsmith_scatter worldsmith_exporters worldsmith_tables worldsmith_qa
  PRIVATE hwy::hwy TBB::tbb nlohmann_json::nlohmann_json ZLIB::ZLIB)

add_executable(worldsmith main.cpp big_allocations.cpp)
target_link_libraries(worldsmith PRIVATE worldsmith_pipeline CLI11::CLI11 TBB::tbb)
set_target_properties(worldsmith PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# Rewrites the generated parts of the schema and the spec reference (`make spec-docs`).
add_executable(worldsmith_spec_docs spec_docs_main.cpp)
target_link_libraries(worldsmith_spec_docs PRIVATE worldsmith_pipeline nlohmann_json::nlohmann_json)
