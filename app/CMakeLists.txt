# Experiments and metrics over the library that only the CLI, the tests and the benchmarks use
# (the Hertz indentation, the study's error and Pareto metrics, force continuity).
add_library(analysis STATIC analysis/indentation.cpp analysis/metrics.cpp)
target_include_directories(analysis PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(analysis PUBLIC sim_io PRIVATE softcontact_warnings)

# The version header, regenerated every build (cheap) so the commit in --version and run.json is current.
set(VERSION_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/softcontact_version.hpp)
add_custom_target(softcontact_version
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${VERSION_HEADER} -DVERSION=${PROJECT_VERSION}
    -P ${PROJECT_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${VERSION_HEADER} VERBATIM)

# The commands as a library: the CLI (main.cpp) and the Python module's run() are two faces of it.
add_library(cli STATIC version.cpp diff.cpp csv_table.cpp runner.cpp run_support.cpp study.cpp study_knobs.cpp study_plan.cpp
  study_result.cpp info_cmd.cpp study_report.cpp claims_run.cpp claims_report.cpp run_output.cpp hertz.cpp claims.cpp report.cpp mesh_cmd.cpp writers/vtk_series.cpp
  writers/step_report.cpp writers/step_times.cpp scene_load.cpp)
target_link_libraries(cli PUBLIC sim_io analysis PRIVATE softcontact_warnings)
add_dependencies(cli softcontact_version)
target_include_directories(cli PUBLIC ${PROJECT_SOURCE_DIR} PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_compile_definitions(cli PRIVATE SOFTCONTACT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(TARGET sim_copyleft_tetgen)  # the optional copyleft mesher (sim/CMakeLists.txt)
  target_link_libraries(cli PUBLIC sim_copyleft_tetgen)
endif()
if(TARGET render)
  target_link_libraries(cli PUBLIC render)
  target_compile_definitions(cli PUBLIC SOFTCONTACT_HAVE_RENDER=1)
endif()

add_executable(softcontact main.cpp)
target_link_libraries(softcontact PRIVATE cli CLI11::CLI11 softcontact_warnings)
target_compile_definitions(softcontact PRIVATE SOFTCONTACT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
