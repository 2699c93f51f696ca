configure_file(${CMAKE_CURRENT_SOURCE_DIR}/worldsmith_version.h.in ${CMAKE_CURRENT_BINARY_DIR}/worldsmith_version.h @ONLY)
add_library(worldsmith_exporters files.cpp png.cpp landscape.cpp preview.cpp manifest.cpp gltf.cpp terrain_gltf.cpp road_files.cpp instance_files.cpp water_files.cpp)
target_include_directories(worldsmith_exporters PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(worldsmith_exporters PUBLIC worldsmith_mesh worldsmith_roads worldsmith_water worldsmith_scatter
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE PNG::PNG OpenSSL::Crypto TBB::tbb draco::draco meshoptimizer::meshoptimizer)

# The offline viewer's files, embedded in the binary (viewer/ and the pinned
# three.js of tools/, which `make tools` installs) with the assembler's .incbin.
set(THREE_DIR ${PROJECT_SOURCE_DIR}/tools/node_modules/three)
if(NOT EXISTS ${THREE_DIR}/build/three.module.js)
  message(FATAL_ERROR "three.js is not installed in tools/node_modules: run `make tools` (npm ci in tools/)")
endif()
set(VIEWER_ASSETS
  "index.html=${PROJECT_SOURCE_DIR}/viewer/index.html"
  "viewer.js=${PROJECT_SOURCE_DIR}/viewer/viewer.js"
  "style.css=${PROJECT_SOURCE_DIR}/viewer/style.css"
  "lib/LICENSE-three.txt=${THREE_DIR}/LICENSE"
  "lib/three.core.js=${THREE_DIR}/build/three.core.js"
  "lib/three.module.js=${THREE_DIR}/build/three.module.js"
  "lib/BufferGeometryUtils.js=${THREE_DIR}/examples/jsm/utils/BufferGeometryUtils.js"
  "lib/SkeletonUtils.js=${THREE_DIR}/examples/jsm/utils/SkeletonUtils.js"
  "lib/GLTFLoader.js=${THREE_DIR}/examples/jsm/loaders/GLTFLoader.js"
  "lib/DRACOLoader.js=${THREE_DIR}/examples/jsm/loaders/DRACOLoader.js"
  "lib/OrbitControls.js=${THREE_DIR}/examples/jsm/controls/OrbitControls.js"
  "lib/draco_wasm_wrapper.js=${THREE_DIR}/examples/jsm/libs/draco/gltf/draco_wasm_wrapper.js"
  "lib/draco_decoder.wasm=${THREE_DIR}/examples/jsm/libs/draco/gltf/draco_decoder.wasm")
set(VIEWER_ASM "")
set(VIEWER_TABLE "")
set(VIEWER_DEPENDS "")
set(k 0)
foreach(entry ${VIEWER_ASSETS})
  string(REPLACE "=" ";" parts "${entry}")
  list(GET parts 0 key)
  list(GET parts 1 file)
  string(APPEND VIEWER_ASM "asm(\".section .rodata\\n.balign 16\\nws_viewer_${k}_begin:\\n.incbin \\\"${file}\\\"\\nws_viewer_${k}_end:\\n.previous\");\n")
  string(APPEND VIEWER_ASM "extern \"C\" const char ws_viewer_${k}_begin[], ws_viewer_${k}_end[];\n")
  string(APPEND VIEWER_TABLE "      {\"${key}\", {ws_viewer_${k}_begin, std::size_t(ws_viewer_${k}_end - ws_viewer_${k}_begin)}},\n")
  list(APPEND VIEWER_DEPENDS ${file})
  math(EXPR k "${k} + 1")
endforeach()
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/viewer_assets.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/viewer_assets.cpp @ONLY)
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/viewer_assets.cpp PROPERTIES OBJECT_DEPENDS "${VIEWER_DEPENDS}")
target_sources(worldsmith_exporters PRIVATE viewer_files.cpp ${CMAKE_CURRENT_BINARY_DIR}/viewer_assets.cpp)
