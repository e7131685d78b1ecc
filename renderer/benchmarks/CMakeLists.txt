gridlight_add_benchmark(renderer_benchmark
  SOURCES render_benchmark.cpp
  LINKS gridlight_renderer opencv_imgcodecs)
