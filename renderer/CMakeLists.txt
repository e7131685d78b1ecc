# gridlight_renderer: offscreen OpenGL 3.3 core rendering of virtual content over camera frames.
# No libGL is linked: GL functions come through EGL's or OSMesa's get-proc-address, so both
# backends live in one process (see src/gl_functions.hpp).
find_package(PkgConfig REQUIRED)
pkg_check_modules(GRIDLIGHT_EGL REQUIRED IMPORTED_TARGET egl)
pkg_check_modules(GRIDLIGHT_OSMESA REQUIRED IMPORTED_TARGET osmesa)

gridlight_add_library(gridlight_renderer
  SOURCES
    src/gl_platform.cpp src/platform_egl.cpp src/platform_osmesa.cpp src/gl_functions.cpp
    src/shader_sources.cpp src/shader_program.cpp src/gpu_resources.cpp
    src/camera_maps.cpp src/image_pass.cpp src/scene_pass.cpp src/pixel_copy.cpp
    src/renderer.cpp src/options.cpp src/malloc_tuning.cpp src/builtin_shapes.cpp src/image_output.cpp
  PUBLIC_LINKS gridlight_core gridlight_geometry gridlight_mesh opencv_core
  PRIVATE_LINKS PkgConfig::GRIDLIGHT_EGL PkgConfig::GRIDLIGHT_OSMESA opencv_imgproc opencv_imgcodecs
                opencv_calib3d opencv_videoio)

add_subdirectory(tests)
add_subdirectory(benchmarks)
