# The engine (floors 1-4 of the layout: base/, mesh/, contact/, models/, the body, the step report,
# the world and its frame snapshot): no OpenGL, no JSON, no files, no child processes.
add_library(sim STATIC
  base/parallel.cpp base/serial_worker.cpp base/simd_available.cpp
  mesh/mesh.cpp mesh/mesher.cpp mesh/stuffing.cpp mesh/geometry.cpp mesh/embedding.cpp
  contact/spatial_hash.cpp contact/penetration.cpp contact/penalty.cpp contact/redistribute.cpp contact/probe.cpp
  contact/step_detect.cpp contact/step_response.cpp
  models/model_factory.cpp models/corotational_fem.cpp models/block_matrix.cpp models/block_pcg.cpp
  models/fem_kernel.cpp models/rotation.cpp models/xpbd.cpp
  body.cpp step_report.cpp world.cpp world_integrate.cpp snapshot.cpp haptic_loop.cpp)
target_include_directories(sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(sim PUBLIC Eigen3::Eigen Threads::Threads PRIVATE softcontact_warnings)

# The I/O library on top of it (io/): files read and written atomically, the JSON reader and the
# scene format, one reader a mesh or surface format, the surface check and the mesher cache, and
# child processes (the copyleft mesher, the video encoder).
add_library(sim_io STATIC
  io/atomic_file.cpp io/read_file.cpp io/process.cpp io/json_reader.cpp io/path_csv.cpp
  io/scene.cpp io/scene_bodies.cpp io/mesh_io.cpp io/mesh/tetgen.cpp io/mesh/gmsh.cpp io/mesh/vtk.cpp
  io/mesh/stl.cpp io/mesh/obj.cpp io/mesh/ply.cpp io/surface.cpp io/surface_mesher.cpp)
target_link_libraries(sim_io PUBLIC sim nlohmann_json::nlohmann_json PRIVATE softcontact_warnings)
# The fuzzers' coverage feedback instruments the readers only: in the engine it would slow the
# sanitizer pass of the suite several times over and guide no fuzzer.
if(SOFTCONTACT_FUZZ)
  target_compile_options(sim_io PRIVATE -fsanitize=fuzzer-no-link)
endif()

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
  target_link_libraries(sim_copyleft_tetgen PUBLIC sim_io PRIVATE softcontact_warnings)
  target_compile_definitions(sim_copyleft_tetgen PUBLIC SOFTCONTACT_HAVE_TETGEN=1)
endif()
