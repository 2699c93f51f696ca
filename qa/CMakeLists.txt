add_library(worldsmith_qa mesh_checks.cpp self_intersections.cpp topology.cpp rules.cpp qa.cpp report.cpp)
target_link_libraries(worldsmith_qa PUBLIC worldsmith_mesh worldsmith_exporters nlohmann_json::nlohmann_json
  PRIVATE worldsmith_tables CGAL::CGAL OpenMeshCore TBB::tbb)
