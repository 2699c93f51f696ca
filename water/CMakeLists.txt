add_library(worldsmith_water water.cpp)
target_link_libraries(worldsmith_water PUBLIC worldsmith_mesh worldsmith_terrain worldsmith_roads PRIVATE TBB::tbb)
