# Scatter comes with its own issue; the target exists so the layout and arrows are fixed now.
add_library(worldsmith_scatter INTERFACE)
target_link_libraries(worldsmith_scatter INTERFACE worldsmith_mesh worldsmith_roads)
