# One libFuzzer binary per parser: fuzz_scene, fuzz_gmsh, fuzz_vtk, fuzz_tetgen, fuzz_surface.
foreach(target scene gmsh vtk tetgen surface)
  add_executable(fuzz_${target} fuzz_targets.cpp)
  target_compile_definitions(fuzz_${target} PRIVATE FUZZ_TARGET=${target})
  target_link_libraries(fuzz_${target} PRIVATE sim_io)
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer-no-link)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
