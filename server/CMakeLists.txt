# unfold-server: the HTTP service (issue 4). httplib lives only in the HTTP edge (http_api.cc,
# http_server.cc, routes/) and main.cc, which include no Eigen (httplib pulls in <resolv.h>,
# whose `_res` macro breaks Eigen).
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(Threads REQUIRED)
# --redis (replicas on Redis Streams): hiredis, Debian libhiredis-dev.
pkg_check_modules(HIREDIS REQUIRED IMPORTED_TARGET hiredis)

# proto/openapi.json embedded at build time as a byte array (no raw-string delimiter issues).
set(UNFOLD_OPENAPI_JSON ${CMAKE_SOURCE_DIR}/proto/openapi.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${UNFOLD_OPENAPI_JSON})
file(READ ${UNFOLD_OPENAPI_JSON} UNFOLD_OPENAPI_HEX HEX)
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," UNFOLD_OPENAPI_BYTES "${UNFOLD_OPENAPI_HEX}")
configure_file(src/openapi_embed.cc.in ${CMAKE_CURRENT_BINARY_DIR}/openapi_embed.cc @ONLY)

# The web page at / (issue 19, docs/web.md), embedded at build time: every server/web/*.html, *.js,
# *.css and *.svg (index.html at /, the others at /ui/<name>), three.js from npm (the version
# pinned in server/web/package.json, installed into server/web/node_modules by
# scripts/install-node-tools.sh) and the options JSON Schema. A host tool
# (tools/embed_assets.cc) writes them into web_assets.cc: identity and gzip bytes and an ETag.
set(UNFOLD_WEB_DIR ${CMAKE_SOURCE_DIR}/server/web)
set(UNFOLD_THREE_DIR ${UNFOLD_WEB_DIR}/node_modules/three)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${UNFOLD_WEB_DIR}/package.json)
file(READ ${UNFOLD_WEB_DIR}/package.json UNFOLD_WEB_PACKAGE)
string(JSON UNFOLD_THREE_WANTED GET "${UNFOLD_WEB_PACKAGE}" dependencies three)
set(UNFOLD_THREE_HAVE "")
if(EXISTS ${UNFOLD_THREE_DIR}/package.json)
  file(READ ${UNFOLD_THREE_DIR}/package.json UNFOLD_THREE_PACKAGE)
  string(JSON UNFOLD_THREE_HAVE ERROR_VARIABLE UNFOLD_THREE_ERROR GET "${UNFOLD_THREE_PACKAGE}" version)
endif()
if(NOT UNFOLD_THREE_HAVE STREQUAL UNFOLD_THREE_WANTED)
  message(FATAL_ERROR
    "The web page needs three ${UNFOLD_THREE_WANTED} in ${UNFOLD_THREE_DIR} (found: "
    "'${UNFOLD_THREE_HAVE}'): run scripts/install-node-tools.sh (npm ci --prefix server/web), "
    "then configure again")
endif()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${UNFOLD_THREE_DIR}/package.json)

find_package(ZLIB REQUIRED)
add_executable(unfold-embed-assets tools/embed_assets.cc)
target_link_libraries(unfold-embed-assets PRIVATE ZLIB::ZLIB unfold_warnings)
set_target_properties(unfold-embed-assets PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                      ${CMAKE_CURRENT_BINARY_DIR})

function(unfold_web_type file out)
  get_filename_component(ext ${file} LAST_EXT)
  string(TOLOWER "${ext}" ext)
  if(ext STREQUAL ".html")
    set(type "text/html; charset=utf-8")
  elseif(ext STREQUAL ".js" OR ext STREQUAL ".mjs")
    set(type "text/javascript; charset=utf-8")
  elseif(ext STREQUAL ".css")
    set(type "text/css; charset=utf-8")
  elseif(ext STREQUAL ".svg")
    set(type "image/svg+xml")
  elseif(ext STREQUAL ".json")
    set(type "application/json")
  elseif(ext STREQUAL ".wasm")
    set(type "application/wasm")
  else()
    set(type "text/plain; charset=utf-8")
  endif()
  set(${out} "${type}" PARENT_SCOPE)
endfunction()

# The manifest: URL path, Content-Type, mode, file (tab-separated, one asset a line).
set(UNFOLD_WEB_MANIFEST "")
set(UNFOLD_WEB_SOURCES "")
macro(unfold_web_asset path file mode)
  if(${ARGC} GREATER 3)
    set(_type "${ARGV3}")
  else()
    unfold_web_type(${file} _type)
  endif()
  string(APPEND UNFOLD_WEB_MANIFEST "${path}\t${_type}\t${mode}\t${file}\n")
  list(APPEND UNFOLD_WEB_SOURCES ${file})
endmacro()

# Whatever the page's files are when CMake runs (re-globbed at build time: a new file, or one
# removed, configures again); none of them is required.
file(GLOB UNFOLD_WEB_PAGE_FILES CONFIGURE_DEPENDS ${UNFOLD_WEB_DIR}/*.html ${UNFOLD_WEB_DIR}/*.js
     ${UNFOLD_WEB_DIR}/*.css ${UNFOLD_WEB_DIR}/*.svg)
list(SORT UNFOLD_WEB_PAGE_FILES)
foreach(file ${UNFOLD_WEB_PAGE_FILES})
  get_filename_component(name ${file} NAME)
  if(name STREQUAL "index.html")
    unfold_web_asset(/ ${file} copy)
  else()
    unfold_web_asset(/ui/${name} ${file} copy)
  endif()
endforeach()
unfold_web_asset(/ui/options.schema.json ${CMAKE_SOURCE_DIR}/proto/schemas/options.schema.json copy)
foreach(name three.module.js three.core.js)
  unfold_web_asset(/ui/three/${name} ${UNFOLD_THREE_DIR}/build/${name} copy)
endforeach()
foreach(rel controls/OrbitControls.js loaders/GLTFLoader.js loaders/DRACOLoader.js
            utils/BufferGeometryUtils.js utils/SkeletonUtils.js)
  unfold_web_asset(/ui/three/addons/${rel} ${UNFOLD_THREE_DIR}/examples/jsm/${rel} three-addon)
endforeach()
foreach(name draco_wasm_wrapper.js draco_decoder.wasm)
  unfold_web_asset(/ui/three/draco/${name}
                   ${UNFOLD_THREE_DIR}/examples/jsm/libs/draco/gltf/${name} copy)
endforeach()
unfold_web_asset(/ui/three/LICENSE ${UNFOLD_THREE_DIR}/LICENSE copy "text/plain; charset=utf-8")

set(UNFOLD_WEB_MANIFEST_FILE ${CMAKE_CURRENT_BINARY_DIR}/web_assets.manifest)
file(WRITE ${UNFOLD_WEB_MANIFEST_FILE}.new "${UNFOLD_WEB_MANIFEST}")
file(COPY_FILE ${UNFOLD_WEB_MANIFEST_FILE}.new ${UNFOLD_WEB_MANIFEST_FILE} ONLY_IF_DIFFERENT)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cc
  COMMAND unfold-embed-assets ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cc ${UNFOLD_WEB_MANIFEST_FILE}
  DEPENDS unfold-embed-assets ${UNFOLD_WEB_MANIFEST_FILE} ${UNFOLD_WEB_SOURCES}
  COMMENT "Embedding the web page's files (docs/web.md)"
  VERBATIM)
# Generated literals of a few MiB: no project warnings (-Woverlength-strings under -Wpedantic).
add_library(unfold_web_assets STATIC ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cc)
target_include_directories(unfold_web_assets PUBLIC src)
target_compile_options(unfold_web_assets PRIVATE -Wno-overlength-strings)

add_library(unfold_service STATIC
  src/alloc_counter.cc
  src/config.cc
  src/problem.cc
  src/mesh_codec.cc
  src/job_store.cc
  src/job.cc
  src/jobs.cc
  src/job_runner.cc
  src/job_retention.cc
  src/redis_client.cc
  src/redis_jobs.cc
  src/service_metrics.cc
  src/log.cc
  ${CMAKE_CURRENT_BINARY_DIR}/openapi_embed.cc
)
target_include_directories(unfold_service PUBLIC src)
target_link_libraries(unfold_service
  PUBLIC unfold_gltf unfold_voxel unfold_json unfold_io unfold_solver unfold_platform Threads::Threads
  PRIVATE PkgConfig::HIREDIS unfold_warnings)

# The HTTP edge (the gate and route table, the routes by resource, the connection layer), also
# linked by the request-path fuzzer.
add_library(unfold_http STATIC
  src/http_api.cc
  src/http_server.cc
  src/routes/respond.cc
  src/routes/submission.cc
  src/routes/system.cc
  src/routes/jobs.cc
  src/routes/results.cc
  src/routes/events.cc
  src/routes/web.cc
)
target_link_libraries(unfold_http PUBLIC unfold_service PkgConfig::HTTPLIB
                      PRIVATE unfold_web_assets unfold_warnings)
if(UNFOLD_BUILD_FUZZERS)  # coverage for tests/server's libFuzzer target
  target_compile_options(unfold_service PRIVATE -fsanitize=fuzzer-no-link)
  target_compile_options(unfold_http PRIVATE -fsanitize=fuzzer-no-link)
endif()

# The counting malloc (alloc_counter.h) in the executable only; sanitizer builds keep theirs.
if(UNFOLD_SANITIZE)
  add_executable(unfold-server src/main.cc)
else()
  add_executable(unfold-server src/main.cc src/alloc_counter_malloc.cc)
endif()
target_link_libraries(unfold-server PRIVATE unfold_http unfold_warnings)
# The assimp formats' decoder child, found beside unfold-server (unfold/scene/decode_sandbox.h).
if(TARGET unfold-decode)
  add_dependencies(unfold-server unfold-decode)
endif()
# A thread-safe BLAS for the solver pool (solver/platform/blas_threads.h).
unfold_link_thread_safe_blas(unfold-server)
target_compile_definitions(unfold-server PRIVATE UNFOLD_VERSION="${PROJECT_VERSION}")
target_compile_definitions(unfold_http PRIVATE UNFOLD_VERSION="${PROJECT_VERSION}")

# The C++ client example (client_examples/cpp_client.cc), exercised by tests/server.
add_executable(unfold-client-example ${CMAKE_SOURCE_DIR}/client_examples/cpp_client.cc)
target_link_libraries(unfold-client-example PRIVATE PkgConfig::HTTPLIB nlohmann_json::nlohmann_json
                      unfold_warnings)
