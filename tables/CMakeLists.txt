# Tables of keys for the JSON files users write (the world spec, QA rules): reading, schema, docs.
add_library(worldsmith_tables generate.cpp)
target_link_libraries(worldsmith_tables PUBLIC worldsmith_mesh worldsmith_exporters nlohmann_json::nlohmann_json)
