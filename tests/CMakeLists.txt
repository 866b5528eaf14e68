add_executable(sim_tests test_main.cpp test_hard_cases.cpp test_mesh.cpp test_mesh_io.cpp test_mesher.cpp test_deformable.cpp test_corotational.cpp
  test_spatial_hash.cpp test_penetration.cpp test_penalty.cpp test_redistribute.cpp test_probe.cpp test_world.cpp test_world_stage_inputs.cpp
  test_scene.cpp test_analysis.cpp test_rotation.cpp test_parallel.cpp test_atomic_file.cpp test_snapshot.cpp
  test_fem_kernel.cpp test_block_matrix.cpp test_block_pcg.cpp test_json_reader.cpp test_attachments.cpp test_world_threads.cpp test_surface.cpp)
target_link_libraries(sim_tests PRIVATE sim_io analysis GTest::gtest softcontact_warnings)
if(TARGET sim_copyleft_tetgen)
  target_link_libraries(sim_tests PRIVATE sim_copyleft_tetgen)
endif()
target_include_directories(sim_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(sim_tests PRIVATE SOFTCONTACT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
include(GoogleTest)
gtest_discover_tests(sim_tests DISCOVERY_TIMEOUT 60)

# A step's allocations, counted by replacing operator new: a binary of its own, so the replacement
# touches no other test (GCC's -Wmismatched-new-delete cannot see that new and delete are both ours).
# Not in the sanitizer tree: ASan's runtime owns operator new (the default tree runs it).
if(NOT CMAKE_CXX_FLAGS MATCHES "fsanitize=address")
  add_executable(alloc_tests test_main.cpp test_step_allocations.cpp)
  target_link_libraries(alloc_tests PRIVATE sim_io GTest::gtest softcontact_warnings)
  target_include_directories(alloc_tests PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(alloc_tests PRIVATE SOFTCONTACT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(alloc_tests PRIVATE -Wno-mismatched-new-delete)
  endif()
  gtest_discover_tests(alloc_tests DISCOVERY_TIMEOUT 60)
endif()

if(TARGET render)
  add_executable(render_tests test_main.cpp test_render.cpp test_render_thread.cpp)
  target_link_libraries(render_tests PRIVATE render sim_io GTest::gtest softcontact_warnings)
  target_include_directories(render_tests PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(render_tests PRIVATE SOFTCONTACT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SOFTCONTACT_BINARY_DIR="${PROJECT_BINARY_DIR}" SOFTCONTACT_CLI="$<TARGET_FILE:softcontact>" SOFTCONTACT_NO_FP_TRAPS=1)
  add_dependencies(render_tests softcontact)
  gtest_discover_tests(render_tests DISCOVERY_TIMEOUT 60 PROPERTIES RUN_SERIAL TRUE)
endif()

# The CLI end to end: run each shipped scene for a few frames, bad input, diff.
add_executable(cli_tests test_main.cpp test_cli.cpp test_cli_diff.cpp test_cli_provenance.cpp test_cli_resume.cpp
  test_cli_step_times.cpp)
target_link_libraries(cli_tests PRIVATE sim_io GTest::gtest softcontact_warnings)
target_include_directories(cli_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(cli_tests PRIVATE SOFTCONTACT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SOFTCONTACT_CLI="$<TARGET_FILE:softcontact>" $<$<TARGET_EXISTS:render>:SOFTCONTACT_HAVE_RENDER=1>)
add_dependencies(cli_tests softcontact)
gtest_discover_tests(cli_tests DISCOVERY_TIMEOUT 60)

# The 100 000-step run: its own binary and ctest entry (LongRun.*), run by `make test` and CI,
# not by the sanitizer run (`make asan` excludes it: hours under ASan).
add_executable(long_tests test_main.cpp test_long_run.cpp)
target_link_libraries(long_tests PRIVATE sim_io analysis GTest::gtest softcontact_warnings)
target_include_directories(long_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(long_tests PRIVATE SOFTCONTACT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(long_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 5400 LABELS long)

# A planned study through GNU parallel and the Slurm script, against the one-machine study.
add_test(NAME Study.PlanRunByParallelAndSlurmMatchesOneMachine
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/study_plan.sh $<TARGET_FILE_DIR:softcontact> ${PROJECT_SOURCE_DIR}/scenes
    ${PROJECT_SOURCE_DIR})
set_tests_properties(Study.PlanRunByParallelAndSlurmMatchesOneMachine PROPERTIES TIMEOUT 600)
# The same plan through a real `sbatch --array` on a private single-node Slurm (tests/slurm_array.sh).
add_test(NAME Study.PlanRunBySbatchArrayMatchesOneMachine
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_array.sh $<TARGET_FILE_DIR:softcontact> ${PROJECT_SOURCE_DIR}/scenes
    ${PROJECT_SOURCE_DIR})
set_tests_properties(Study.PlanRunBySbatchArrayMatchesOneMachine PROPERTIES TIMEOUT 600)

# --video read back by ffprobe (tests/video.sh).
if(TARGET render)
  add_test(NAME Video.FfprobeReadsTheVideos
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/video.sh $<TARGET_FILE_DIR:softcontact> ${PROJECT_SOURCE_DIR}/scenes)
  set_tests_properties(Video.FfprobeReadsTheVideos PROPERTIES TIMEOUT 600)
endif()

# The Python module with pytest, by Debian's Python (tests/python): against the CLI it wraps.
if(TARGET softcontact_python)
  add_test(NAME Python.ModuleMatchesTheCli
    COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(Python.ModuleMatchesTheCli PROPERTIES TIMEOUT 900 LABELS python
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;SOFTCONTACT_CLI=$<TARGET_FILE:softcontact>;SOFTCONTACT_SCENES=${PROJECT_SOURCE_DIR}/scenes;SOFTCONTACT_BUILD=${PROJECT_BINARY_DIR};SOFTCONTACT_SOURCE=${PROJECT_SOURCE_DIR};MPLBACKEND=Agg")
endif()

# The README's how-tos, each block run as written (tests/readme_examples.sh).
if(TARGET render)
  add_test(NAME Readme.HowTosRunAsWritten
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/readme_examples.sh ${PROJECT_SOURCE_DIR}/README.md
      $<TARGET_FILE_DIR:softcontact> ${PROJECT_SOURCE_DIR}/scenes $<IF:$<TARGET_EXISTS:softcontact_python>,python,no-python>)
  set_tests_properties(Readme.HowTosRunAsWritten PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE)
endif()

# The house rules a change can break silently: no file over 450 lines in sim/, app/, render/,
# python/, no function over 80 lines outside tests/, and an engine that includes no reader
# (scripts/check_sizes.py).
find_program(SOFTCONTACT_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT SOFTCONTACT_PYTHON3)
  find_program(SOFTCONTACT_PYTHON3 python3)
endif()
if(SOFTCONTACT_PYTHON3)
  add_test(NAME House.NoLongFileOrFunctionAndTheEngineIncludesNoReader
    COMMAND ${SOFTCONTACT_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/check_sizes.py --functions ${PROJECT_SOURCE_DIR})
endif()
