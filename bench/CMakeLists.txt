add_executable(worldsmith_bench noise_bench.cpp terrain_bench.cpp)
target_link_libraries(worldsmith_bench PRIVATE worldsmith_pipeline TBB::tbb benchmark::benchmark benchmark::benchmark_main)
target_compile_definitions(worldsmith_bench PRIVATE WORLDSMITH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
