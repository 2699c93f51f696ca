include(GoogleTest)
file(GLOB WORLDSMITH_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(worldsmith_tests ${WORLDSMITH_TEST_SOURCES})
target_link_libraries(worldsmith_tests PRIVATE worldsmith_pipeline worldsmith_exporters worldsmith_roads hwy::hwy TBB::tbb
  nlohmann_json::nlohmann_json ZLIB::ZLIB GTest::gtest GTest::gtest_main)
target_compile_definitions(worldsmith_tests PRIVATE
  WORLDSMITH_BINARY="$<TARGET_FILE:worldsmith>"
  WORLDSMITH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(worldsmith_tests worldsmith)
gtest_discover_tests(worldsmith_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)

if(WORLDSMITH_FUZZ)
  add_executable(worldsmith_gltf_fuzzer fuzz/gltf_fuzzer.cpp)
  target_link_libraries(worldsmith_gltf_fuzzer PRIVATE worldsmith_exporters)
  target_link_options(worldsmith_gltf_fuzzer PRIVATE -fsanitize=fuzzer)
endif()

# The viewer is JavaScript in a real browser: not run again under the sanitizers
# (the C++ that writes it runs there in the default world's test).
if(NOT WORLDSMITH_SANITIZE)
  add_test(NAME Viewer.DefaultPackInChromiumFromFileAndFromWorldsmithView
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/viewer_test.sh $<TARGET_FILE:worldsmith> ${PROJECT_SOURCE_DIR})
  set_tests_properties(Viewer.DefaultPackInChromiumFromFileAndFromWorldsmithView PROPERTIES TIMEOUT 600)
endif()

# Distributed builds on a one-node Slurm cluster that the test starts (and stops) when none runs.
add_test(NAME Slurm.DefaultWorldThroughSubmitIsTheOneMachineBuild
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_test.sh $<TARGET_FILE:worldsmith> ${PROJECT_SOURCE_DIR})
set_tests_properties(Slurm.DefaultWorldThroughSubmitIsTheOneMachineBuild PROPERTIES TIMEOUT 900)
