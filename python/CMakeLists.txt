# The Python module `softcontact` (pybind11), over the same static libraries as the CLI.
# Built into build/python (PYTHONPATH=build/python); `cmake --install build --component python
# --prefix P` puts it in P/lib/pythonX.Y/site-packages (a virtual environment's prefix works as is).
pybind11_add_module(softcontact_python MODULE module.cpp world.cpp scene.cpp)
set_target_properties(softcontact_python PROPERTIES OUTPUT_NAME softcontact
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_include_directories(softcontact_python PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(softcontact_python PRIVATE cli render sim_io softcontact_warnings)
# The type stubs beside the module, so editors and mypy find them in build/python too.
add_custom_command(TARGET softcontact_python POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/softcontact.pyi ${CMAKE_BINARY_DIR}/python/softcontact.pyi
  VERBATIM)

set(SOFTCONTACT_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages"
  CACHE STRING "Where `cmake --install --component python` puts the module, relative to the prefix")
install(TARGETS softcontact_python LIBRARY DESTINATION ${SOFTCONTACT_PYTHON_INSTALL_DIR} COMPONENT python)
install(FILES softcontact.pyi DESTINATION ${SOFTCONTACT_PYTHON_INSTALL_DIR} COMPONENT python)
