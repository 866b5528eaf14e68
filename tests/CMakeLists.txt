add_executable(sim_tests test_main.cpp test_mesh.cpp test_mesh_io.cpp test_mesher.cpp test_deformable.cpp
  test_spatial_hash.cpp test_penetration.cpp test_penalty.cpp test_redistribute.cpp test_probe.cpp test_world.cpp)
target_link_libraries(sim_tests PRIVATE sim GTest::gtest softcontact_warnings)
target_include_directories(sim_tests PRIVATE ${PROJECT_SOURCE_DIR})
include(GoogleTest)
gtest_discover_tests(sim_tests DISCOVERY_TIMEOUT 60)
