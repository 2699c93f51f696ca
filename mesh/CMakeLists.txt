add_library(worldsmith_mesh error.cpp distance.cpp heightfield.cpp tin.cpp tin_borders.cpp vertical_error.cpp terrain_mesh.cpp error_scan.cpp)
target_include_directories(worldsmith_mesh PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(worldsmith_mesh PRIVATE CGAL::CGAL TBB::tbb hwy::hwy)
