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
)
target_link_libraries(unfold_http PUBLIC unfold_service PkgConfig::HTTPLIB PRIVATE unfold_warnings)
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
# A thread-safe BLAS for the solver pool (solver/platform/blas_threads.h).
unfold_link_thread_safe_blas(unfold-server)
target_compile_definitions(unfold-server PRIVATE UNFOLD_VERSION="${PROJECT_VERSION}")
target_compile_definitions(unfold_http PRIVATE UNFOLD_VERSION="${PROJECT_VERSION}")

# The C++ client example (client_examples/cpp_client.cc), exercised by tests/server.
add_executable(unfold-client-example ${CMAKE_SOURCE_DIR}/client_examples/cpp_client.cc)
target_link_libraries(unfold-client-example PRIVATE PkgConfig::HTTPLIB nlohmann_json::nlohmann_json
                      unfold_warnings)
