#include <cstdio>
#include "gridlight/renderer/renderer.hpp"
#include <opencv2/imgcodecs.hpp>
using namespace gridlight;
int main(int argc, char** argv) {
  RendererOptions o;
  if (argc > 1) o.backend = parse_gl_backend(argv[1]);
  Renderer r(o);
  std::printf("%s | %s | %s | msaa %d\n", r.backend_name().c_str(), r.gl_renderer().c_str(), r.gl_version().c_str(), r.msaa_samples());
  CameraFrame f;
  f.intrinsics.image_size = {640, 480}; f.intrinsics.fx = 500; f.intrinsics.fy = 500; f.intrinsics.cx = 319.5; f.intrinsics.cy = 239.5;
  f.cam_from_world = RigidTransform::from_rodrigues({0.3, 0.4, 0}, {0, 0, 3});
  f.image = cv::imread(GRIDLIGHT_DATA_DIR "/images/opencv_samples/left01.jpg");
  r.add_object(make_cube(1.0));
  r.add_object(make_axes(1.5), Material{Shading::kUnlit});
  auto res = r.render(f);
  std::printf("%s\n", res.timings.summary().c_str());
  cv::imwrite(argc > 2 ? argv[2] : "/tmp/smoke.png", r.read_image());
}
