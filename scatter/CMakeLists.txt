add_library(worldsmith_scatter asset.cpp ground.cpp scatter.cpp)
find_package(embree 3 REQUIRED)
target_link_libraries(worldsmith_scatter PUBLIC worldsmith_mesh PRIVATE embree TBB::tbb)
