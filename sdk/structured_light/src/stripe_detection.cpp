#include "stripe_detection.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace gridlight::detail {
namespace {

void gaussian_kernels(double sigma, cv::Mat& g, cv::Mat& g2) {
  const int radius = std::max(1, static_cast<int>(std::ceil(3.0 * sigma)));
  g.create(2 * radius + 1, 1, CV_32F);
  g2.create(2 * radius + 1, 1, CV_32F);
  double sum = 0.0;
  for (int k = -radius; k <= radius; ++k) {
    const double v = std::exp(-0.5 * k * k / (sigma * sigma));
    g.at<float>(k + radius) = static_cast<float>(v);
    sum += v;
  }
  g /= sum;
  // Scale-normalised second derivative (sigma^2 * d2G/dt2): its response to a stripe does not
  // depend on sigma. Mean removed so flat regions give exactly zero.
  double mean = 0.0;
  for (int k = -radius; k <= radius; ++k) {
    const double t = k / sigma;
    const double v = (t * t - 1.0) * g.at<float>(k + radius);
    g2.at<float>(k + radius) = static_cast<float>(v);
    mean += v;
  }
  mean /= g2.rows;
  g2 -= mean;
}

// A curve under construction during linking.
struct OpenCurve {
  StripeCurve curve;
  float last_across = 0;
  int last_along = 0;
  float slope = 0;  // d across / d along
};

// Approximate local maximum: the max over the 3x3 blocks of `block` px around each pixel's block.
// Only used as a relative threshold, so block granularity is enough, and it costs one pass instead
// of a large dilation.
cv::Mat local_maximum(const cv::Mat& image, int block) {
  const int bw = (image.cols + block - 1) / block, bh = (image.rows + block - 1) / block;
  cv::Mat blocks(bh, bw, CV_32F, cv::Scalar(0));
  for (int y = 0; y < image.rows; ++y) {
    const float* p = image.ptr<float>(y);
    float* b = blocks.ptr<float>(y / block);
    for (int x = 0; x < image.cols; ++x) b[x / block] = std::max(b[x / block], p[x]);
  }
  cv::Mat grown;
  cv::dilate(blocks, grown, cv::Mat());
  cv::Mat full(image.size(), CV_32F);
  for (int y = 0; y < image.rows; ++y) {
    const float* b = grown.ptr<float>(y / block);
    float* f = full.ptr<float>(y);
    for (int x = 0; x < image.cols; ++x) f[x] = b[x / block];
  }
  return full;
}

// Least-squares line across = across0 + slope * (along - along0) through the first or last `n`
// samples of a curve, leaving out the `skip` samples at that very end (at least 5 remain).
struct EndLine {
  float along0 = 0, across0 = 0, slope = 0;
  float at(float along) const { return across0 + slope * (along - along0); }
};
bool fit_end(const StripeCurve& c, bool front, int n, int skip, EndLine& line) {
  const int size = static_cast<int>(c.samples.size()) - skip;
  if (size < 5) return false;
  const int m = std::min(n, size);
  const int first = front ? skip : size - m;
  const double t0 = c.samples[first].along;
  double st = 0, sx = 0, stt = 0, stx = 0;
  for (int k = first; k < first + m; ++k) {
    const double t = c.samples[k].along - t0, x = c.samples[k].across;
    st += t, sx += x, stt += t * t, stx += t * x;
  }
  const double det = m * stt - st * st;
  if (det <= 1e-9) return false;
  const double b = (m * stx - st * sx) / det;
  line.along0 = static_cast<float>(t0);
  line.across0 = static_cast<float>((sx - b * st) / m);
  line.slope = static_cast<float>(b);
  return true;
}

}  // namespace

bool StripeCurve::across_at(float along, float extend, float& across) const {
  if (samples.empty()) return false;
  const StripeSample& first = samples.front();
  const StripeSample& last = samples.back();
  if (along < first.along - extend || along > last.along + extend) return false;
  if (samples.size() == 1) {
    across = first.across;
    return true;
  }
  auto slope_between = [](const StripeSample& a, const StripeSample& b) {
    return (b.across - a.across) / std::max(1.0f, b.along - a.along);
  };
  if (along <= first.along) {
    const StripeSample& next = samples[std::min<size_t>(samples.size() - 1, 3)];
    across = first.across + slope_between(first, next) * (along - first.along);
    return true;
  }
  if (along >= last.along) {
    const StripeSample& prev = samples[samples.size() - 1 - std::min<size_t>(samples.size() - 1, 3)];
    across = last.across + slope_between(prev, last) * (along - last.along);
    return true;
  }
  auto it = std::lower_bound(samples.begin(), samples.end(), along,
                             [](const StripeSample& s, float a) { return s.along < a; });
  const StripeSample& b = *it;
  if (b.along == along) {
    across = b.across;
    return true;
  }
  const StripeSample& a = *(it - 1);
  const float t = (along - a.along) / (b.along - a.along);
  across = a.across + t * (b.across - a.across);
  return true;
}

void compute_ridges(const cv::Mat& bgr, const cv::Mat& mask, double sigma, RidgeImages& vertical,
                    RidgeImages& horizontal_transposed, double wide_sigma, double wide_ratio) {
  cv::Mat channels[3];
  cv::split(bgr, channels);
  cv::Mat brightest;
  cv::max(channels[0], channels[1], brightest);
  cv::max(brightest, channels[2], brightest);
  cv::Mat gray;
  brightest.convertTo(gray, CV_32F);

  cv::Mat g, g2;
  gaussian_kernels(sigma, g, g2);
  cv::Mat ixx, iyy;
  cv::sepFilter2D(gray, ixx, CV_32F, g2, g, cv::Point(-1, -1), 0.0, cv::BORDER_REFLECT);
  cv::sepFilter2D(gray, iyy, CV_32F, g, g2, cv::Point(-1, -1), 0.0, cv::BORDER_REFLECT);
  cv::Mat across_v = -ixx, along_v = cv::abs(iyy);
  cv::Mat across_h = -iyy, along_h = cv::abs(ixx);

  // A stripe much wider than the fine scale (a near surface, defocus) has a flat top: the fine
  // second derivative nearly vanishes at its centre and peaks at its two edges instead. The
  // coarse scale takes over there; the ratio keeps ordinary stripes on the fine, more precise one.
  // A family's along-stripe curvature comes from the same scale as its across one, so the
  // anisotropy test compares like with like.
  cv::Mat wide_v, wide_h;
  if (wide_sigma > 0.0) {
    cv::Mat gw, g2w, ixx_w, iyy_w;
    gaussian_kernels(wide_sigma, gw, g2w);
    cv::sepFilter2D(gray, ixx_w, CV_32F, g2w, gw, cv::Point(-1, -1), 0.0, cv::BORDER_REFLECT);
    cv::sepFilter2D(gray, iyy_w, CV_32F, gw, g2w, cv::Point(-1, -1), 0.0, cv::BORDER_REFLECT);
    // The scale is chosen per neighbourhood (the strongest response of each scale within a few
    // pixels), not per pixel: a stripe's profile must come from one scale for the non-maximum
    // suppression and the sub-pixel fit across it to make sense.
    const float ratio = static_cast<float>(wide_ratio);
    const int reach = 2 * static_cast<int>(std::ceil(wide_sigma)) + 1;
    const cv::Mat box_x = cv::getStructuringElement(cv::MORPH_RECT, {2 * reach + 1, 1});
    const cv::Mat box_y = cv::getStructuringElement(cv::MORPH_RECT, {1, 2 * reach + 1});
    cv::Mat peak_fv, peak_wv, peak_fh, peak_wh;
    cv::dilate(across_v, peak_fv, box_x);
    cv::dilate(-ixx_w, peak_wv, box_x);
    cv::dilate(across_h, peak_fh, box_y);
    cv::dilate(-iyy_w, peak_wh, box_y);
    wide_v = cv::Mat::zeros(gray.size(), CV_8U);
    wide_h = cv::Mat::zeros(gray.size(), CV_8U);
    for (int y = 0; y < gray.rows; ++y) {
      const float* wx = ixx_w.ptr<float>(y);
      const float* wy = iyy_w.ptr<float>(y);
      const float* pfv = peak_fv.ptr<float>(y);
      const float* pwv = peak_wv.ptr<float>(y);
      const float* pfh = peak_fh.ptr<float>(y);
      const float* pwh = peak_wh.ptr<float>(y);
      float* av = across_v.ptr<float>(y);
      float* lv = along_v.ptr<float>(y);
      float* ah = across_h.ptr<float>(y);
      float* lh = along_h.ptr<float>(y);
      uchar* mv = wide_v.ptr<uchar>(y);
      uchar* mh = wide_h.ptr<uchar>(y);
      for (int x = 0; x < gray.cols; ++x) {
        if (pwv[x] > 0.0f && pwv[x] > ratio * std::max(0.0f, pfv[x])) av[x] = -wx[x], lv[x] = std::abs(wy[x]), mv[x] = 1;
        if (pwh[x] > 0.0f && pwh[x] > ratio * std::max(0.0f, pfh[x])) ah[x] = -wy[x], lh[x] = std::abs(wx[x]), mh[x] = 1;
      }
    }
  }

  cv::Mat smooth;
  cv::GaussianBlur(gray, smooth, cv::Size(3, 3), 0.7);
  vertical.gray = smooth;
  cv::transpose(smooth, horizontal_transposed.gray);
  vertical.across = across_v;
  vertical.along = along_v;
  vertical.bgr = bgr;
  vertical.mask = mask;
  vertical.wide = wide_v;

  cv::transpose(across_h, horizontal_transposed.across);
  cv::transpose(along_h, horizontal_transposed.along);
  cv::transpose(bgr, horizontal_transposed.bgr);
  if (!mask.empty()) cv::transpose(mask, horizontal_transposed.mask);
  else horizontal_transposed.mask.release();
  if (!wide_h.empty()) cv::transpose(wide_h, horizontal_transposed.wide);
  else horizontal_transposed.wide.release();
}

std::vector<StripeCurve> detect_stripes(const RidgeImages& ridges, const StripeDetectionParams& params,
                                        int* sample_count) {
  const cv::Mat& across = ridges.across;
  const cv::Mat& along = ridges.along;
  const int width = across.cols, height = across.rows;
  const cv::Mat local_max = local_maximum(across, std::max(4, params.local_window / 2));

  std::vector<OpenCurve> open;
  std::vector<int> owner(width + 4, -1);  // curve last seen near each column
  int samples_found = 0;
  const int base_off = params.background_offset;

  for (int y = 0; y < height; ++y) {
    const float* r = across.ptr<float>(y);
    const float* a = along.ptr<float>(y);
    const float* lm = local_max.ptr<float>(y);
    const float* g = ridges.gray.ptr<float>(y);
    const uchar* m = ridges.mask.empty() ? nullptr : ridges.mask.ptr<uchar>(y);
    const cv::Vec3b* px = ridges.bgr.ptr<cv::Vec3b>(y);
    const uchar* wide = ridges.wide.empty() ? nullptr : ridges.wide.ptr<uchar>(y);
    for (int x = 0; x < width; ++x) {
      const float v = r[x];
      if (v <= params.min_strength) continue;
      // On the first and last columns only the inner neighbour can be compared: a stripe centred
      // on the outermost pixels (its node cut by the border) peaks there.
      const bool at_border = x == 0 || x == width - 1;
      if ((x > 0 && v <= r[x - 1]) || (x < width - 1 && v < r[x + 1])) continue;
      if (v < params.relative_strength * lm[x]) continue;
      if (v < params.anisotropy * a[x]) continue;
      if (m && !m[x]) continue;
      // A wide stripe reads its background and integrates its colour further out.
      const bool is_wide = wide && wide[x];
      const int off = is_wide ? 2 * base_off - 1 : base_off;
      const int half = is_wide ? 3 : 2;
      // Beside the frame border only the inner side is background: clamped to the border, the
      // outer sample of a stripe running along the first or last columns is the stripe itself.
      const bool left_in = x - off >= 0, right_in = x + off <= width - 1;
      const float side = left_in && right_in ? std::max(g[x - off], g[x + off]) : left_in ? g[x - off] : g[x + off];
      if (g[x] - side < params.symmetry * v) continue;
      // No parabola through a border pixel (the filter mirrored the frame there, so it would put
      // every such stripe half a pixel outside): the pixel centre, within half a pixel.
      const float denom = at_border ? 0.0f : r[x - 1] - 2.0f * v + r[x + 1];
      float delta = denom < 0.0f ? 0.5f * (r[x - 1] - r[x + 1]) / denom : 0.0f;
      delta = std::clamp(delta, -0.5f, 0.5f);

      StripeSample s;
      s.along = static_cast<float>(y);
      s.across = x + delta;
      s.strength = v;
      s.clean = a[x] < 0.5f * v;
      // Colour integrated across the stripe profile (x-2..x+2) minus the background beside it:
      // lateral chromatic aberration shifts the channels' peaks apart towards the image border,
      // so the centre pixel alone drifts in hue across the frame while the integral does not.
      const bool left_bg = x - off - 1 >= 0, right_bg = x + off + 1 <= width - 1;
      const cv::Vec3b left = px[left_bg ? x - off - 1 : x + off + 1];
      const cv::Vec3b right = px[right_bg ? x + off + 1 : x - off - 1];
      cv::Vec3f sum(0, 0, 0);
      for (int dx = -half; dx <= half; ++dx) {
        const cv::Vec3b c = px[std::clamp(x + dx, 0, width - 1)];
        sum += cv::Vec3f(c[0], c[1], c[2]);
      }
      // Scaled to the 5-px integral so chroma thresholds hold at both scales.
      const float n_px = 2.0f * half + 1.0f;
      for (int k = 0; k < 3; ++k) s.colour[k] = (sum[k] - n_px * std::min(left[k], right[k])) * (5.0f / n_px);
      ++samples_found;

      // Link to the open curve whose prediction is closest.
      int best = -1;
      float best_err = static_cast<float>(params.link_tolerance);
      const int cx = static_cast<int>(s.across);
      // Curves last seen as far away as the slope (at most 1 px per row) can carry them over the
      // longest gap: with +-2 px only, a stripe slanted by 35-45 degrees lost its curve at every
      // crossing (the sweep's box tops, the head's neck).
      const int reach = params.max_gap + 1;
      for (int k = std::max(0, cx - reach); k <= std::min(width - 1, cx + reach); ++k) {
        const int id = owner[k];
        if (id < 0) continue;
        OpenCurve& oc = open[id];
        const int gap = y - oc.last_along;
        if (gap <= 0 || gap > params.max_gap + 1) continue;
        const float predicted = oc.last_across + oc.slope * gap;
        const float err = std::abs(predicted - s.across) - 0.15f * (gap - 1);
        if (err < best_err) {
          best_err = err;
          best = id;
        }
      }
      if (best < 0) {
        best = static_cast<int>(open.size());
        open.emplace_back();
        open.back().slope = 0.0f;
      } else {
        // Slope over the last ~8 samples: single-row steps are too noisy to extrapolate across
        // the gap a crossing leaves.
        OpenCurve& oc = open[best];
        const std::vector<StripeSample>& prev = oc.curve.samples;
        const StripeSample& back = prev[prev.size() > 8 ? prev.size() - 8 : 0];
        const float span = static_cast<float>(y) - back.along;
        oc.slope = span > 0 ? std::clamp((s.across - back.across) / span, -1.0f, 1.0f) : 0.0f;
      }
      OpenCurve& oc = open[best];
      oc.curve.samples.push_back(s);
      oc.last_across = s.across;
      oc.last_along = y;
      owner[cx] = best;
    }
  }
  if (sample_count) *sample_count = samples_found;

  // Join fragments: a stripe slanted by 20-40 degrees, or crossing dark print, often breaks into
  // pieces that overlap by a few samples or leave a gap; a later piece that continues an earlier
  // one's line is appended to it.
  std::vector<int> order(open.size());
  for (size_t k = 0; k < open.size(); ++k) order[k] = static_cast<int>(k);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return open[a].curve.samples.front().along < open[b].curve.samples.front().along;
  });
  std::vector<bool> absorbed(open.size(), false);
  for (size_t oi = 0; oi < order.size(); ++oi) {
    const int b = order[oi];
    StripeCurve& cb = open[b].curve;
    if (cb.samples.size() < 3) continue;
    const StripeSample& start = cb.samples.front();
    int best = -1;
    float best_err = static_cast<float>(params.link_tolerance);
    for (size_t oj = 0; oj < oi; ++oj) {
      const int a = order[oj];
      if (absorbed[a]) continue;
      const StripeCurve& ca = open[a].curve;
      if (ca.samples.size() < 3) continue;
      const float end = ca.samples.back().along;
      const float gap = start.along - end;
      if (gap < -4.0f || gap > 2.0f * params.max_gap) continue;
      if (cb.samples.back().along <= end) continue;
      float predicted;
      if (!ca.across_at(start.along, std::max(0.0f, gap) + 1.0f, predicted)) continue;
      float err = std::abs(predicted - start.across) - 0.05f * std::max(0.0f, gap);
      EndLine la, lb;
      const int skip = params.join_fit_skip;
      if (gap > 0.0f && fit_end(ca, false, params.join_fit_samples, skip, la) &&
          fit_end(cb, true, params.join_fit_samples, skip, lb) &&
          std::abs(la.slope - lb.slope) < params.join_fit_max_slope_diff) {
        // Without skipped samples each line is held against the other piece's end sample (the
        // test before the skip existed, kept for skip = 0).
        const float fit_err =
            skip > 0 ? std::abs(la.at(end + 0.5f * gap) - lb.at(end + 0.5f * gap)) - 0.05f * gap
                     : std::max(std::abs(la.at(start.along) - start.across), std::abs(lb.at(end) - ca.samples.back().across)) -
                           0.05f * gap;
        if (fit_err <= params.join_fit_tolerance) err = std::min(err, fit_err);
      }
      if (err < best_err) best_err = err, best = a;
    }
    if (best < 0) continue;
    StripeCurve& ca = open[best].curve;
    const float end = ca.samples.back().along;
    for (const StripeSample& smp : cb.samples)
      if (smp.along > end) ca.samples.push_back(smp);
    absorbed[b] = true;
    // The joined curve keeps its place in `order` (by start), so later pieces can still attach.
  }

  std::vector<StripeCurve> curves;
  for (size_t k = 0; k < open.size(); ++k) {
    if (absorbed[k]) continue;
    OpenCurve& oc = open[k];
    if (static_cast<int>(oc.curve.samples.size()) < params.min_samples) continue;
    curves.push_back(std::move(oc.curve));
  }
  return curves;
}

}  // namespace gridlight::detail
