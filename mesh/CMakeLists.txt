add_library(worldsmith_mesh heightfield.cpp)
target_include_directories(worldsmith_mesh PUBLIC ${PROJECT_SOURCE_DIR})
