# One libFuzzer binary per parser: fuzz_scene, fuzz_gmsh, fuzz_vtk, fuzz_tetgen, fuzz_surface over
# the library's readers; fuzz_csv (diff's CSV reader) and fuzz_result (a study job's result) over
# the CLI's.
foreach(target scene gmsh vtk tetgen surface csv result)
  add_executable(fuzz_${target} fuzz_targets.cpp)
  target_compile_definitions(fuzz_${target} PRIVATE FUZZ_TARGET=${target})
  if(target STREQUAL "csv" OR target STREQUAL "result")
    target_compile_definitions(fuzz_${target} PRIVATE FUZZ_CLI=1)
    target_link_libraries(fuzz_${target} PRIVATE cli)
  else()
    target_link_libraries(fuzz_${target} PRIVATE sim_io)
  endif()
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer-no-link)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
