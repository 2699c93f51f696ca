# Roads come with their own issue; the target exists so the layout and arrows are fixed now.
add_library(worldsmith_roads INTERFACE)
target_link_libraries(worldsmith_roads INTERFACE worldsmith_mesh)
