// The estimator pipeline (lol/pipeline.hpp): the mask estimator, then r_t with the mask.
#include "lol/pipeline.hpp"

#include <string>

#include "api.hpp"
#include "check.hpp"

namespace lol {

LightCones estimate_light_cones(const PipelineOptions& options, int64_t channels, int64_t height,
                                int64_t width, Layout layout,
                                const std::vector<EpisodeView>& episodes) {
  constexpr const char* api = "lol::estimate_light_cones";
  detail::check_options(api, options.edges);
  detail::check_radius_options(api, options.radius);
  const Shape frame{1, channels, height, width, layout};
  const int64_t frame_size = detail::check_shape(api, frame);
  if (!(options.dataset_quantile > 0.0f && options.dataset_quantile <= 1.0f)) {
    detail::fail(Status::invalid_argument, api,
                 "options.dataset_quantile = " + detail::show(options.dataset_quantile) +
                     ", must be in (0, 1]");
  }
  if (options.batch < 1) {
    detail::fail(Status::invalid_argument, api,
                 "options.batch = " + std::to_string(options.batch) + ", must be >= 1");
  }
  for (size_t e = 0; e < episodes.size(); ++e) {
    if (episodes[e].frames == nullptr || episodes[e].length < 1) {
      detail::fail(Status::invalid_argument, api,
                   "episodes[" + std::to_string(e) + "] has frames = null or length = " +
                       std::to_string(episodes[e].length) + " (must be >= 1)");
    }
  }

  // Calls body(prev, next, shape) on batches of consecutive transitions of every episode.
  auto for_each_batch = [&](auto&& body) {
    for (size_t e = 0; e < episodes.size(); ++e) {
      const int64_t transitions = episodes[e].length - 1;
      for (int64_t t = 0; t < transitions; t += options.batch) {
        const int64_t n = transitions - t < options.batch ? transitions - t : options.batch;
        const float* prev = episodes[e].frames + t * frame_size;
        body(e, t, prev, prev + frame_size, Shape{n, channels, height, width, layout});
      }
    }
  };

  LightCones out;
  if (options.use_mask) {
    MaskEstimator estimator(options.mask, height, width);
    for_each_batch([&](size_t, int64_t, const float* prev, const float* next, const Shape& s) {
      estimator.add(options.edges, s, prev, next);
    });
    out.mask = estimator.finalize(&out.reference_radius);
  } else {
    out.mask.assign(static_cast<size_t>(height * width), 1.0f);
    out.reference_radius = options.mask.reference_radius;
  }
  out.radius.resize(episodes.size());
  for (size_t e = 0; e < episodes.size(); ++e) {
    out.radius[e].resize(static_cast<size_t>(episodes[e].length - 1));
  }
  for_each_batch([&](size_t e, int64_t t, const float* prev, const float* next, const Shape& s) {
    detail::light_cone_radius(api, options.edges, options.radius, s, prev, next,
                              options.use_mask ? out.mask.data() : nullptr,
                              out.radius[e].data() + t);
  });
  for (const auto& r : out.radius)
    out.histogram.add(r.data(), static_cast<int64_t>(r.size()));
  out.dataset_radius = out.histogram.quantile(options.dataset_quantile);
  return out;
}

}  // namespace lol
