// lol's dilation and OpenCV's cv::dilate on one float plane, as lol_bench_opencv and
// lol_bench_pairs compare them: the planes, the two calls, and the check that they agree before
// either is timed.
#pragma once

#include <cfloat>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <lol/lol.hpp>

#include "bench_data.hpp"  // random_plane, dilate_lol

namespace lol_bench {

inline cv::Mat square(int32_t r) {
  return cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * r + 1, 2 * r + 1));
}

// cv::dilate with its default border ("the maximum is not affected by the border"), which is
// lol's clipped window.
inline void dilate_opencv(const cv::Mat& src, const cv::Mat& kernel, cv::Mat& dst) {
  cv::dilate(src, dst, kernel, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT,
             cv::morphologyDefaultBorderValue());
}

[[noreturn]] inline void dilate_mismatch(const std::string& message) {
  std::fprintf(stderr, "the dilations differ: %s\n", message.c_str());
  std::abort();
}

inline void expect_equal(const std::vector<float>& want, const float* got,
                         const std::string& what) {
  for (size_t p = 0; p < want.size(); ++p) {
    if (!(got[p] == want[p])) {
      dilate_mismatch(what + ": element " + std::to_string(p) + " is " + std::to_string(got[p]) +
                      ", lol gives " + std::to_string(want[p]));
    }
  }
}

// lol's output, against OpenCV's with its default border and with an explicit -FLT_MAX one; a
// mismatch aborts the run.
inline void check_dilate(int64_t n, int32_t r) {
  cv::setNumThreads(1);
  auto a = random_plane(n, 1);
  std::vector<float> want(a.size()), got(a.size());
  dilate_lol(n, a.data(), r, want.data());
  const cv::Mat src(static_cast<int>(n), static_cast<int>(n), CV_32F, a.data());
  cv::Mat dst(static_cast<int>(n), static_cast<int>(n), CV_32F, got.data());
  const std::string what = "dilation N=" + std::to_string(n) + " r=" + std::to_string(r);
  dilate_opencv(src, square(r), dst);
  if (dst.ptr<float>() != got.data()) dilate_mismatch(what + ": cv::dilate reallocated its output");
  expect_equal(want, got.data(), what + ", cv::dilate with the default border");
  cv::dilate(src, dst, square(r), cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(-FLT_MAX));
  expect_equal(want, got.data(), what + ", cv::dilate with a -FLT_MAX border");
}

}  // namespace lol_bench
