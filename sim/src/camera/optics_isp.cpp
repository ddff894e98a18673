// The lens stages (defocus, lateral chromatic aberration) on the linear radiance and the
// ISP stages after the tone curve (sharpen, chroma denoise, YUV subsampling). They run
// only when enabled, outside the fused passes of pipeline.cpp, so the default path is
// untouched. Equations and order: docs/camera.md.
#include "camera/pipeline.hpp"
#include "camera/row_pool.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace lfsim::sim::camera_detail {

std::vector<float> gaussian_taps(double sigma_px) {
  const int r = static_cast<int>(std::ceil(3.0 * sigma_px));
  std::vector<double> g(static_cast<std::size_t>(2 * r + 1));
  double sum = 0.0;
  for (int i = -r; i <= r; ++i) {
    const double v = std::exp(-0.5 * i * i / (sigma_px * sigma_px));
    g[static_cast<std::size_t>(i + r)] = v;
    sum += v;
  }
  std::vector<float> taps(g.size());
  for (std::size_t i = 0; i < g.size(); ++i) taps[i] = static_cast<float>(g[i] / sum);
  return taps;
}

cv::Mat disc_kernel(double radius_px) {
  const int R = static_cast<int>(std::ceil(radius_px + 0.5)) - 1;
  const int n = 2 * R + 1;
  // Area of the disc over the square [i - 1/2, i + 1/2] x [j - 1/2, j + 1/2]: the
  // integral over x of the overlap of [j - 1/2, j + 1/2] with the chord
  // [-h(x), h(x)], h = sqrt(r^2 - x^2), by the midpoint rule on kSteps slices (the chord
  // is smooth but at the disc's left and right ends, where its sqrt singularity costs
  // O(kSteps^-1.5) relative: < 1e-4 of a tap at 512).
  constexpr int kSteps = 512;
  cv::Mat k(n, n, CV_64FC1, cv::Scalar(0.0));
  const double r2 = radius_px * radius_px;
  for (int i = -R; i <= R; ++i) {
    for (int s = 0; s < kSteps; ++s) {
      const double x = i - 0.5 + (s + 0.5) / kSteps;
      if (x * x >= r2) continue;
      const double h = std::sqrt(r2 - x * x);
      for (int j = -R; j <= R; ++j) {
        const double len = std::min(j + 0.5, h) - std::max(j - 0.5, -h);
        if (len > 0) k.at<double>(j + R, i + R) += len / kSteps;
      }
    }
  }
  k /= cv::sum(k)[0];
  cv::Mat out;
  k.convertTo(out, CV_32F);
  return out;
}

void radial_scale_channel(const cv::Mat& in, cv::Mat& out, int c, double k, int y0, int y1) {
  // w, h >= 2 (CmosCamera::capture checks it), so a sample and its right/lower neighbour exist.
  const int w = in.cols, h = in.rows;
  const double cx = 0.5 * (w - 1), cy = 0.5 * (h - 1);
  const double inv = 1.0 / (1.0 + k);
  // Source column of each output column, once per image: x -> cx + (x - cx) / (1 + k).
  std::vector<int> x0(static_cast<std::size_t>(w)), x1(static_cast<std::size_t>(w));
  std::vector<float> fx(static_cast<std::size_t>(w));
  for (int x = 0; x < w; ++x) {
    const double u = std::clamp(cx + (x - cx) * inv, 0.0, static_cast<double>(w - 1));
    const int i = std::min(static_cast<int>(u), w - 2);
    x0[static_cast<std::size_t>(x)] = i;
    x1[static_cast<std::size_t>(x)] = std::min(i + 1, w - 1);
    fx[static_cast<std::size_t>(x)] = static_cast<float>(u - i);
  }
  for (int y = y0; y < y1; ++y) {
    const double v = std::clamp(cy + (y - cy) * inv, 0.0, static_cast<double>(h - 1));
    const int j = std::min(static_cast<int>(v), h - 2);
    const float fy = static_cast<float>(v - j);
    const float* r0 = in.ptr<float>(j);
    const float* r1 = in.ptr<float>(std::min(j + 1, h - 1));
    float* o = out.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      const std::size_t xs = static_cast<std::size_t>(x);
      const int a = 3 * x0[xs] + c, b = 3 * x1[xs] + c;
      const float top = r0[a] + fx[xs] * (r0[b] - r0[a]);
      const float bottom = r1[a] + fx[xs] * (r1[b] - r1[a]);
      o[3 * x + c] = top + fy * (bottom - top);
    }
  }
}

cv::Mat optics_pass(const cv::Mat& radiance, const DefocusStage& defocus, const LateralCaStage& ca, int threads) {
  if (!defocus.enabled && !ca.enabled) return radiance;
  cv::Mat img = radiance;
  const int h = radiance.rows;
  if (defocus.enabled) {
    // Each band filters its output rows from the whole input: OpenCV's filters read the
    // rows above and below a band (the halo) from the parent image, and apply the border
    // rule only at the image's own edges.
    cv::Mat blurred(img.size(), CV_32FC3);
    if (defocus.model == "gaussian") {
      const std::vector<float> g = gaussian_taps(defocus.sigma_px);
      const cv::Mat kernel(static_cast<int>(g.size()), 1, CV_32FC1, const_cast<float*>(g.data()));
      for_row_bands(threads, h, [&](int y0, int y1) {
        cv::Mat band = blurred.rowRange(y0, y1);
        cv::sepFilter2D(img.rowRange(y0, y1), band, CV_32F, kernel, kernel, cv::Point(-1, -1), 0.0,
                        cv::BORDER_REPLICATE);
      }, 1);  // one band per thread: a filter has a set-up cost
    } else {
      const cv::Mat kernel = disc_kernel(defocus.radius_px);
      for_row_bands(threads, h, [&](int y0, int y1) {
        cv::Mat band = blurred.rowRange(y0, y1);
        cv::filter2D(img.rowRange(y0, y1), band, CV_32F, kernel, cv::Point(-1, -1), 0.0, cv::BORDER_REPLICATE);
      }, 1);  // one band per thread: a filter has a set-up cost
    }
    img = blurred;
  }
  if (ca.enabled) {
    cv::Mat out(img.size(), CV_32FC3);
    for_row_bands(threads, h, [&](int y0, int y1) {
      img.rowRange(y0, y1).copyTo(out.rowRange(y0, y1));  // green as it is
      if (ca.red_scale != 0.0) radial_scale_channel(img, out, 0, ca.red_scale, y0, y1);
      if (ca.blue_scale != 0.0) radial_scale_channel(img, out, 2, ca.blue_scale, y0, y1);
    });
    img = out;
  }
  return img;
}

void to_ycc(const cv::Mat& bgr32, Ycc& out) {
  out.y.create(bgr32.size(), CV_32FC1);
  out.cb.create(bgr32.size(), CV_32FC1);
  out.cr.create(bgr32.size(), CV_32FC1);
  to_ycc_rows(bgr32, out, 0, bgr32.rows);
}

void to_ycc_rows(const cv::Mat& bgr32, Ycc& out, int y0, int y1) {
  for (int y = y0; y < y1; ++y) {
    const float* p = bgr32.ptr<float>(y);
    float* Y = out.y.ptr<float>(y);
    float* cb = out.cb.ptr<float>(y);
    float* cr = out.cr.ptr<float>(y);
    for (int x = 0; x < bgr32.cols; ++x) {
      const float b = p[3 * x], g = p[3 * x + 1], r = p[3 * x + 2];
      const float l = 0.299f * r + 0.587f * g + 0.114f * b;
      Y[x] = l;
      cb[x] = 128.0f + (b - l) / 1.772f;
      cr[x] = 128.0f + (r - l) / 1.402f;
    }
  }
}

namespace {

inline float clamp_255(float v) {
  v = v < 0.0f ? 0.0f : v;
  return v > 255.0f ? 255.0f : v;
}

}  // namespace

void from_ycc(const Ycc& ycc, cv::Mat& bgr32) {
  bgr32.create(ycc.y.size(), CV_32FC3);
  from_ycc_rows(ycc, bgr32, 0, bgr32.rows);
}

void from_ycc_rows(const Ycc& ycc, cv::Mat& bgr32, int y0, int y1) {
  for (int y = y0; y < y1; ++y) {
    const float* Y = ycc.y.ptr<float>(y);
    const float* cb = ycc.cb.ptr<float>(y);
    const float* cr = ycc.cr.ptr<float>(y);
    float* p = bgr32.ptr<float>(y);
    for (int x = 0; x < bgr32.cols; ++x) {
      // The inverse of to_ycc: R = Y + 1.402 (Cr - 128), B = Y + 1.772 (Cb - 128), and G
      // from Y = 0.299 R + 0.587 G + 0.114 B.
      const float r = Y[x] + 1.402f * (cr[x] - 128.0f);
      const float b = Y[x] + 1.772f * (cb[x] - 128.0f);
      const float g = (Y[x] - 0.299f * r - 0.114f * b) / 0.587f;
      p[3 * x] = clamp_255(b);
      p[3 * x + 1] = clamp_255(g);
      p[3 * x + 2] = clamp_255(r);
    }
  }
}

void subsample_chroma(const cv::Mat& plane, int bw, int bh, bool bilinear, cv::Mat& blocks, cv::Mat& out,
                      int threads) {
  const int w = plane.cols, h = plane.rows;
  const int nw = (w + bw - 1) / bw, nh = (h + bh - 1) / bh;
  blocks.create(nh, nw, CV_32FC1);
  out.create(h, w, CV_32FC1);
  // Two passes, each split by its own rows: block rows from the plane, then output rows
  // from the blocks (a bilinear row reads two block rows).
  for_row_bands(threads, nh, [&](int j_begin, int j_end) {
    for (int j = j_begin; j < j_end; ++j) {
      float* brow = blocks.ptr<float>(j);
      const int y1 = std::min(bh * (j + 1), h);
      for (int i = 0; i < nw; ++i) {
        const int x1 = std::min(bw * (i + 1), w);
        float sum = 0.0f;
        for (int y = bh * j; y < y1; ++y) {
          const float* p = plane.ptr<float>(y);
          for (int x = bw * i; x < x1; ++x) sum += p[x];
        }
        brow[i] = sum / static_cast<float>((y1 - bh * j) * (x1 - bw * i));
      }
    }
  });
  if (!bilinear) {
    for_row_bands(threads, h, [&](int y_begin, int y_end) {
      for (int y = y_begin; y < y_end; ++y) {
        const float* brow = blocks.ptr<float>(y / bh);
        float* o = out.ptr<float>(y);
        for (int x = 0; x < w; ++x) o[x] = brow[x / bw];
      }
    });
    return;
  }
  // Block i's centre is at pixel bw i + (bw - 1)/2, so pixel x sits at block coordinate
  // (x - (bw - 1)/2) / bw, clamped to the outer centres.
  auto coord = [](int x, int b, int n, int& i0, int& i1, float& f) {
    const double u = std::clamp((x - 0.5 * (b - 1)) / b, 0.0, static_cast<double>(n - 1));
    i0 = static_cast<int>(u);
    i1 = std::min(i0 + 1, n - 1);
    f = static_cast<float>(u - i0);
  };
  std::vector<int> c0(static_cast<std::size_t>(w)), c1(static_cast<std::size_t>(w));
  std::vector<float> fx(static_cast<std::size_t>(w));
  for (int x = 0; x < w; ++x) {
    const std::size_t k = static_cast<std::size_t>(x);
    coord(x, bw, nw, c0[k], c1[k], fx[k]);
  }
  for_row_bands(threads, h, [&](int y_begin, int y_end) {
    for (int y = y_begin; y < y_end; ++y) {
      int j0, j1;
      float fy;
      coord(y, bh, nh, j0, j1, fy);
      const float* b0 = blocks.ptr<float>(j0);
      const float* b1 = blocks.ptr<float>(j1);
      float* o = out.ptr<float>(y);
      for (int x = 0; x < w; ++x) {
        const std::size_t k = static_cast<std::size_t>(x);
        const float top = b0[c0[k]] + fx[k] * (b0[c1[k]] - b0[c0[k]]);
        const float bottom = b1[c0[k]] + fx[k] * (b1[c1[k]] - b1[c0[k]]);
        o[x] = top + fy * (bottom - top);
      }
    }
  });
}

namespace {

// Separable Gaussian of `sigma_px` into `out`, borders mirrored (reflect-101), as ISPs
// filter; split by output rows, each band reading its halo from the whole of `img`.
void gaussian_blur(const cv::Mat& img, double sigma_px, cv::Mat& out, int threads) {
  const std::vector<float> g = gaussian_taps(sigma_px);
  const cv::Mat kernel(static_cast<int>(g.size()), 1, CV_32FC1, const_cast<float*>(g.data()));
  out.create(img.size(), img.type());
  for_row_bands(threads, img.rows, [&](int y0, int y1) {
    cv::Mat band = out.rowRange(y0, y1);
    cv::sepFilter2D(img.rowRange(y0, y1), band, CV_32F, kernel, kernel, cv::Point(-1, -1), 0.0,
                    cv::BORDER_REFLECT_101);
  }, 1);  // one band per thread: a filter has a set-up cost
}

}  // namespace

cv::Mat isp_post_pass(const cv::Mat& bgr, const SharpenStage& sharpen, const ChromaDenoiseStage& chroma,
                      const YuvStage& yuv, IspScratch& scratch, int threads) {
  if (!sharpen.enabled && !chroma.enabled && !yuv.enabled) return bgr;
  cv::Mat& img = scratch.img;
  Ycc& ycc = scratch.ycc;
  const int h = bgr.rows;
  img.create(bgr.size(), CV_32FC3);
  for_row_bands(threads, h, [&](int y0, int y1) {
    cv::Mat band = img.rowRange(y0, y1);
    bgr.rowRange(y0, y1).convertTo(band, CV_32F);
  });
  const auto ycc_planes = [&] {
    ycc.y.create(img.size(), CV_32FC1);
    ycc.cb.create(img.size(), CV_32FC1);
    ycc.cr.create(img.size(), CV_32FC1);
    for_row_bands(threads, h, [&](int y0, int y1) { to_ycc_rows(img, ycc, y0, y1); });
  };
  const auto back_to_bgr = [&] {
    for_row_bands(threads, h, [&](int y0, int y1) { from_ycc_rows(ycc, img, y0, y1); });
  };
  if (sharpen.enabled) {
    // Unsharp mask: in + amount (in - G * in), clamped; after the whole blur, as a band's
    // blur reads the rows of its neighbours.
    gaussian_blur(img, sharpen.sigma_px, scratch.blurred, threads);
    const float a = static_cast<float>(sharpen.amount);
    const std::size_t row = static_cast<std::size_t>(img.cols) * 3;
    for_row_bands(threads, h, [&](int y0, int y1) {
      float* v = img.ptr<float>(y0);
      const float* g = scratch.blurred.ptr<float>(y0);
      const std::size_t n = row * static_cast<std::size_t>(y1 - y0);
      for (std::size_t i = 0; i < n; ++i) v[i] = clamp_255(v[i] + a * (v[i] - g[i]));
    });
  }
  if (chroma.enabled) {
    ycc_planes();
    for (cv::Mat* c : {&ycc.cb, &ycc.cr}) {
      gaussian_blur(*c, chroma.sigma_px, scratch.plane, threads);
      cv::swap(*c, scratch.plane);
    }
    back_to_bgr();
  }
  if (yuv.enabled) {
    ycc_planes();
    if (yuv.format != "444") {
      const int bh = yuv.format == "420" ? 2 : 1;
      const bool bilinear = yuv.upsample == "bilinear";
      for (cv::Mat* c : {&ycc.cb, &ycc.cr}) {
        subsample_chroma(*c, 2, bh, bilinear, scratch.blocks, scratch.plane, threads);
        cv::swap(*c, scratch.plane);
      }
    }
    back_to_bgr();
  }
  cv::Mat out(bgr.size(), CV_8UC3);
  for_row_bands(threads, h, [&](int y0, int y1) {
    cv::Mat band = out.rowRange(y0, y1);
    img.rowRange(y0, y1).convertTo(band, CV_8U);
  });
  return out;
}

}  // namespace lfsim::sim::camera_detail
