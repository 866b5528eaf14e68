# Experiments and metrics over the library that only the CLI, the tests and the benchmarks use
# (the Hertz indentation, the study's error and Pareto metrics, force continuity).
add_library(analysis STATIC analysis/indentation.cpp analysis/metrics.cpp)
target_include_directories(analysis PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(analysis PUBLIC sim PRIVATE softcontact_warnings)

add_executable(softcontact main.cpp diff.cpp runner.cpp run_support.cpp study.cpp study_knobs.cpp study_plan.cpp study_result.cpp hertz.cpp report.cpp)
target_link_libraries(softcontact PRIVATE sim analysis CLI11::CLI11 softcontact_warnings)
target_compile_definitions(softcontact PRIVATE SOFTCONTACT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(TARGET render)
  target_link_libraries(softcontact PRIVATE render)
  target_compile_definitions(softcontact PRIVATE SOFTCONTACT_HAVE_RENDER=1)
endif()
