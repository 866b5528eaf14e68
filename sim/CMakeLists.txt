add_library(sim STATIC
  atomic_file.cpp mesh.cpp mesh_io.cpp mesher.cpp corotational_fem.cpp rotation.cpp xpbd.cpp
  geometry.cpp spatial_hash.cpp penetration.cpp penalty.cpp redistribute.cpp probe.cpp world.cpp snapshot.cpp scene.cpp validation.cpp parallel.cpp)
target_include_directories(sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(sim PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE softcontact_warnings)
# The per-tet kernel's four-lane AVX2 path must round as its scalar path does (sim/rotation.cpp):
# no a·b + c contracted into an FMA, whatever the flags a user adds. -Wno-psabi: GCC notes that
# passing 32-byte vectors by value changed ABI in GCC 4.6 — irrelevant for these internal,
# always-inline lane helpers, and it was the only diagnostic in the build. -fno-math-errno: the
# lanes' square roots as one vsqrtpd (nothing here reads errno; sqrt is correctly rounded either way).
set_source_files_properties(rotation.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-fno-math-errno;-Wno-psabi")
# The same for the solve's four-lane block products (sim/corotational_fem.cpp, AvxBlocks).
set_source_files_properties(corotational_fem.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-Wno-psabi")
