# The simulation library: no OpenGL. Folders follow the pipeline: base/ (types, threads, files),
# mesh/ (tet meshes, readers, mesher, geometry), contact/ (stages 1-4), models/ (the deformable
# models and their solvers); world, scene and snapshot on top.
add_library(sim STATIC
  base/atomic_file.cpp base/read_file.cpp base/parallel.cpp base/simd_available.cpp base/process.cpp
  mesh/mesh.cpp mesh/mesh_io.cpp mesh/io/tetgen.cpp mesh/io/gmsh.cpp mesh/io/vtk.cpp mesh/mesher.cpp mesh/stuffing.cpp
  mesh/geometry.cpp mesh/embedding.cpp mesh/surface.cpp mesh/surface_mesher.cpp mesh/io/stl.cpp mesh/io/obj.cpp
  mesh/io/ply.cpp
  contact/spatial_hash.cpp contact/penetration.cpp contact/penalty.cpp contact/redistribute.cpp contact/probe.cpp
  contact/step_detect.cpp contact/step_response.cpp
  models/model_factory.cpp models/corotational_fem.cpp models/block_matrix.cpp models/block_pcg.cpp
  models/fem_kernel.cpp models/rotation.cpp models/xpbd.cpp
  json_reader.cpp body.cpp step_report.cpp world.cpp world_integrate.cpp snapshot.cpp scene.cpp)
target_include_directories(sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(sim PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE softcontact_warnings)
# The per-tet kernel's and the solve's four-lane AVX2 paths must round as their scalar paths do:
# no a·b + c contracted into an FMA, whatever the flags a user adds. -Wno-psabi: GCC notes that
# passing 32-byte vectors by value changed ABI in GCC 4.6 — irrelevant for these internal,
# always-inline lane helpers. -fno-math-errno: the lanes' square roots as one vsqrtpd (nothing here
# reads errno; sqrt is correctly rounded either way).
set_source_files_properties(models/rotation.cpp models/fem_kernel.cpp PROPERTIES
  COMPILE_OPTIONS "-ffp-contract=off;-fno-math-errno;-Wno-psabi")
set_source_files_properties(models/corotational_fem.cpp models/block_matrix.cpp models/block_pcg.cpp PROPERTIES
  COMPILE_OPTIONS "-ffp-contract=off;-Wno-psabi")

# The optional copyleft component: TetGen (AGPL-3) run as a child process for surfaces → tets.
# Its own target so that the core above stays free of it (SOFTCONTACT_TETGEN=OFF leaves it out;
# the tools then say which package to install).
option(SOFTCONTACT_TETGEN "build the TetGen (AGPL-3) surface-mesher component" ON)
if(SOFTCONTACT_TETGEN)
  add_library(sim_copyleft_tetgen STATIC copyleft/tetgen.cpp)
  target_link_libraries(sim_copyleft_tetgen PUBLIC sim PRIVATE softcontact_warnings)
  target_compile_definitions(sim_copyleft_tetgen PUBLIC SOFTCONTACT_HAVE_TETGEN=1)
endif()
