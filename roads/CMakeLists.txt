add_library(worldsmith_roads spline.cpp profile.cpp)
target_link_libraries(worldsmith_roads PUBLIC worldsmith_mesh)
