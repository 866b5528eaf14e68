find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA IMPORTED_TARGET osmesa)
pkg_check_modules(EGL IMPORTED_TARGET egl)
pkg_check_modules(SPNG REQUIRED IMPORTED_TARGET spng)
find_library(IMGUI_LIB imgui REQUIRED)
find_library(STB_LIB stb REQUIRED)  # Debian's libimgui.a uses stb_truetype / stb_rect_pack from libstb
find_path(IMGUI_INCLUDE imgui.h PATHS /usr/include/imgui REQUIRED)
if(NOT OSMESA_FOUND AND NOT EGL_FOUND)
  message(FATAL_ERROR "render/: neither OSMesa (libosmesa6-dev) nor EGL (libegl-dev) found")
endif()

set(SHADERS mesh.vert mesh.frag points.vert points.frag lines.vert lines.frag imgui.vert imgui.frag)
list(TRANSFORM SHADERS PREPEND ${PROJECT_SOURCE_DIR}/shaders/ OUTPUT_VARIABLE SHADER_PATHS)
string(REPLACE ";" "|" SHADER_ARG "${SHADER_PATHS}")
set(EMBEDDED ${CMAKE_CURRENT_BINARY_DIR}/shaders_embedded.cpp)
add_custom_command(OUTPUT ${EMBEDDED}
  COMMAND ${CMAKE_COMMAND} -DOUT=${EMBEDDED} "-DSRC=${SHADER_ARG}" -P ${PROJECT_SOURCE_DIR}/cmake/embed_shaders.cmake
  DEPENDS ${SHADER_PATHS} ${PROJECT_SOURCE_DIR}/cmake/embed_shaders.cmake
  COMMENT "Embedding shaders" VERBATIM)

add_library(render STATIC gl.cpp context.cpp image.cpp image_diff.cpp png_writer.cpp video_encoder.cpp render_thread.cpp renderer.cpp scene_overlays.cpp camera.cpp shaders.cpp hud.cpp fonts.cpp plot.cpp plot_svg.cpp ${EMBEDDED})
target_include_directories(render PUBLIC ${PROJECT_SOURCE_DIR} PRIVATE ${IMGUI_INCLUDE})
# OSMesa first: its GL entry points must win over any glvnd libGL (we link no libGL at all).
if(OSMESA_FOUND)
  target_compile_definitions(render PRIVATE SOFTCONTACT_HAVE_OSMESA=1)
  target_link_libraries(render PRIVATE PkgConfig::OSMESA)
endif()
if(EGL_FOUND)
  target_compile_definitions(render PRIVATE SOFTCONTACT_HAVE_EGL=1)
  target_link_libraries(render PRIVATE PkgConfig::EGL)
endif()
target_link_libraries(render PUBLIC sim_io PRIVATE ${IMGUI_LIB} ${STB_LIB} PkgConfig::SPNG Threads::Threads softcontact_warnings)
