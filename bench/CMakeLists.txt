add_executable(softcontact_bench bench_main.cpp)
target_link_libraries(softcontact_bench PRIVATE sim benchmark::benchmark softcontact_warnings)
target_compile_definitions(softcontact_bench PRIVATE SOFTCONTACT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SOFTCONTACT_BINARY_DIR="${PROJECT_BINARY_DIR}")
if(TARGET render)
  target_link_libraries(softcontact_bench PRIVATE render)
  target_compile_definitions(softcontact_bench PRIVATE SOFTCONTACT_HAVE_RENDER=1)
endif()
