// What a trainer runs over its training trajectories before training: the static mask M, the
// light-cone radius r_t of every transition (with M), and the dataset radius.
//
//   1. one pass of the static-mask estimator over every transition -> M and r_ref;
//   2. r_t = lol::light_cone_radius(prev, next, M) for every transition;
//   3. the dataset radius = the dataset_quantile of all r_t (a RadiusHistogram).
#pragma once

#include <cstdint>
#include <vector>

#include "lol/export.h"
#include "lol/light_cone.hpp"
#include "lol/static_mask.hpp"
#include "lol/types.hpp"

namespace lol {

// One episode: `length` frames of (C, H, W) floats, one after the other, each frame in the
// layout given to estimate_light_cones (NCHW frames are (C, H, W), NHWC frames (H, W, C)).
// Its transitions are frame t -> frame t + 1, t = 0 .. length - 2.
struct EpisodeView {
  const float* frames = nullptr;
  int64_t length = 0;  // >= 1
};

struct PipelineOptions {
  Options edges;                  // the boundary extractor's options and num_threads
  MaskOptions mask;               // the static-mask estimator
  RadiusOptions radius;           // r_t (its mask_threshold applies to M)
  bool use_mask = true;           // false: M is all ones and r_t is computed without it
  float dataset_quantile = 0.9f;  // (0, 1]: the dataset radius is this quantile of all r_t
  int64_t batch = 64;             // transitions per call into the library, >= 1
};

struct LightCones {
  std::vector<float> mask;                   // M, height * width (all ones when !use_mask)
  int32_t reference_radius = 0;              // the mask's r_ref (use_mask false: options.mask's)
  std::vector<std::vector<int32_t>> radius;  // r_t per episode: length - 1 entries each
  RadiusHistogram histogram;                 // of every r_t
  int32_t dataset_radius = 0;                // histogram.quantile(dataset_quantile)
};

LOL_API LightCones estimate_light_cones(const PipelineOptions& options, int64_t channels,
                                        int64_t height, int64_t width, Layout layout,
                                        const std::vector<EpisodeView>& episodes);

}  // namespace lol
