# unfold_solver: the numerical core. No HTTP, JSON or threads in here.
add_library(unfold_solver
  src/status.cc
  src/metrics/metrics.cc
  src/metrics/layout_defects.cc
  src/metrics/uv_overlaps.cc
  src/metrics/stored_grid.cc
  src/mesh/disc_mesh.cc
  src/structure/conformal_structure.cc
  src/digital/digital_surface.cc
  src/digital/digital_normals.cc
  src/structure/digital_structure.cc
  src/energy/problem.cc
  src/energy/terms.cc
  src/minimize/cholmod_settings.cc
  src/minimize/flip_barrier.cc
  src/minimize/normal_equations.cc
  src/minimize/complex_preconditioner.cc
  src/minimize/linear_solve.cc
  src/minimize/levenberg_marquardt.cc
  src/minimize/lbfgs.cc
  src/minimize/minimize.cc
  src/start/initialization.cc
  src/minimize/telescoped.cc
  src/minimize/two_level_preconditioner.cc
  src/options.cc
  src/disc/disc_problem.cc
  src/disc/start_layout.cc
  src/disc/fold_safeguard.cc
  src/parameterize.cc
  src/mesh/repair.cc
  src/atlas/charts.cc
  src/atlas/cut_for_packing.cc
  src/atlas/flatten_chart.cc
  src/atlas/chart_flattening.cc
  src/atlas/pack.cc
  src/atlas/repack.cc
  src/atlas/atlas.cc
  src/unwrap_mesh.cc
)
target_include_directories(unfold_solver PUBLIC include PRIVATE src)
target_link_libraries(unfold_solver
  PUBLIC unfold_warnings
  PRIVATE Eigen3::Eigen OpenMeshCore CHOLMOD::CHOLMOD)
target_compile_definitions(unfold_solver PRIVATE _USE_MATH_DEFINES)
# GCC 12 reports a false maybe-uninitialized inside OpenMesh's property containers.
set_source_files_properties(src/mesh/disc_mesh.cc PROPERTIES COMPILE_OPTIONS "-Wno-maybe-uninitialized")
