#include "gridlight/geometry/gl_camera.hpp"

namespace gridlight {

cv::Matx44d gl_from_cv_camera() { return cv::Matx44d(1, 0, 0, 0, 0, -1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1); }

cv::Matx44d gl_view_matrix(const RigidTransform& cam_from_world) {
  return gl_from_cv_camera() * cam_from_world.matrix();
}

cv::Matx44d gl_projection_matrix(const CameraIntrinsics& in, double n, double f) {
  // Pixel centre u (0-based) sits at window x = u + 0.5; row v (top-down) at window
  // y = H - (v + 0.5). Solving x_ndc = 2 x_w / W - 1 for u = fx X/Z + cx with X_gl = X,
  // Z_gl = -Z, w_clip = -Z_gl gives the terms below; rows are flipped on readback.
  const double W = in.image_size.width, H = in.image_size.height;
  cv::Matx44d P = cv::Matx44d::zeros();
  P(0, 0) = 2.0 * in.fx / W;
  P(0, 2) = 1.0 - 2.0 * (in.cx + 0.5) / W;
  P(1, 1) = 2.0 * in.fy / H;
  P(1, 2) = 2.0 * (in.cy + 0.5) / H - 1.0;
  P(2, 2) = -(f + n) / (f - n);
  P(2, 3) = -2.0 * f * n / (f - n);
  P(3, 2) = -1.0;
  return P;
}

GlMatrix to_gl_matrix(const cv::Matx44d& m) {
  GlMatrix out{};
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) out[c * 4 + r] = static_cast<float>(m(r, c));
  }
  return out;
}

}  // namespace gridlight
