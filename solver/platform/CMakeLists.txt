# unfold_platform: what the executables that own threads (unfold-server's solver pool, the
# `unfold` CLI's chart tasks) need from the platform: a BLAS that is safe to call from several
# threads at once (blas_threads.h), and malloc settings for one solve after another
# (allocator.h). Not used by the solver library.
add_library(unfold_platform STATIC blas_threads.cc allocator.cc)
target_include_directories(unfold_platform PUBLIC include)
target_link_libraries(unfold_platform PUBLIC nlohmann_json::nlohmann_json PRIVATE unfold_warnings)

# Debian's openblas-pthread, when installed (scripts/install-deps.sh), linked into `target`
# ahead of CHOLMOD's libblas/liblapack, whatever the system's BLAS alternative says: its
# libraries share their sonames with the alternative's, so CHOLMOD binds to these. Without it
# the executable detects openblas-serial at start (configure_blas) and stays serial.
set(UNFOLD_OPENBLAS_PTHREAD_DIR "/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/openblas-pthread"
    CACHE PATH "Debian's openblas-pthread library folder, linked into unfold-server and unfold")
function(unfold_link_thread_safe_blas target)
  if(EXISTS "${UNFOLD_OPENBLAS_PTHREAD_DIR}/libopenblas.so.0" AND
     EXISTS "${UNFOLD_OPENBLAS_PTHREAD_DIR}/libblas.so.3" AND
     EXISTS "${UNFOLD_OPENBLAS_PTHREAD_DIR}/liblapack.so.3")
    message(STATUS "${target}: thread-safe BLAS from ${UNFOLD_OPENBLAS_PTHREAD_DIR}")
    target_link_libraries(${target} PRIVATE
      "-Wl,--no-as-needed"
      "${UNFOLD_OPENBLAS_PTHREAD_DIR}/libopenblas.so.0"
      "${UNFOLD_OPENBLAS_PTHREAD_DIR}/libblas.so.3"
      "${UNFOLD_OPENBLAS_PTHREAD_DIR}/liblapack.so.3"
      "-Wl,--as-needed")
    set_target_properties(${target} PROPERTIES
      BUILD_RPATH "${UNFOLD_OPENBLAS_PTHREAD_DIR}" INSTALL_RPATH "${UNFOLD_OPENBLAS_PTHREAD_DIR}")
  else()
    message(STATUS "${target}: no openblas-pthread; serial on openblas-serial")
  endif()
endfunction()
