add_executable(softcontact_bench bench_main.cpp)
target_link_libraries(softcontact_bench PRIVATE sim_io analysis benchmark::benchmark softcontact_warnings)
target_compile_definitions(softcontact_bench PRIVATE SOFTCONTACT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SOFTCONTACT_BINARY_DIR="${PROJECT_BINARY_DIR}")
if(TARGET render)
  target_link_libraries(softcontact_bench PRIVATE render)
  target_compile_definitions(softcontact_bench PRIVATE SOFTCONTACT_HAVE_RENDER=1)
endif()

# The Bullet peer (README "A peer side by side"): only when Debian's libbullet-dev is installed.
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(BULLET QUIET IMPORTED_TARGET bullet-float64)
endif()
if(BULLET_FOUND)
  add_executable(softcontact_bullet_peer bullet_peer.cpp)
  target_link_libraries(softcontact_bullet_peer PRIVATE sim_io analysis PkgConfig::BULLET)
  target_compile_definitions(softcontact_bullet_peer PRIVATE SOFTCONTACT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  message(STATUS "Bullet ${BULLET_VERSION} found: building softcontact_bullet_peer")
else()
  message(STATUS "Bullet (libbullet-dev) not found: softcontact_bullet_peer is not built")
endif()
if(BULLET_FOUND)
  # Smoke: both engines run the kidney press side by side and report their ratios.
  add_test(NAME BulletPeer.RunsSideBySide COMMAND softcontact_bullet_peer --duration 0.4)
  set_tests_properties(BulletPeer.RunsSideBySide PROPERTIES
    PASS_REGULAR_EXPRESSION "ratio Bullet / softcontact: median step [0-9.]+, mean step [0-9.]+, max penetration [0-9.]+"
    FAIL_REGULAR_EXPRESSION "non-finite" TIMEOUT 600 LABELS peer)
endif()

# docs/performance.md, as make bench writes it: its tables parse and name every benchmark.
add_test(NAME PerformanceDoc.TablesParseAndNameEveryBenchmark
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/test_perf_doc.py ${PROJECT_SOURCE_DIR}/docs/performance.md
    $<TARGET_FILE:softcontact_bench>)
