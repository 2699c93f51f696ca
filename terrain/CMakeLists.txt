add_library(worldsmith_terrain noise.cpp terrain.cpp drainage.cpp landform.cpp erosion.cpp masks.cpp)
target_link_libraries(worldsmith_terrain PUBLIC worldsmith_mesh PRIVATE hwy::hwy TBB::tbb)
