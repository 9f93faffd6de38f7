// The static-source mask estimator (lol/static_mask.hpp): integer counts per pixel, so adding,
// merging in any order and finalizing give the same bits wherever the data was counted.
#include "lol/static_mask.hpp"

#include <cstdint>
#include <cstring>
#include <string>

#include "api.hpp"
#include "check.hpp"
#include "dispatch.hpp"
#include "parallel.hpp"
#include "planes.hpp"
#include "transition.hpp"
#include "workspace.hpp"

namespace lol {

namespace {

constexpr char kMagic[8] = {'L', 'O', 'L', 'M', 'A', 'S', 'K', '\0'};
constexpr uint32_t kFormatVersion = 1;

void check_mask_options(const char* api, const MaskOptions& o) {
  using detail::fail;
  using detail::show;
  if (o.reference_radius < -1) {
    fail(Status::invalid_argument, api,
         "mask_options.reference_radius = " + std::to_string(o.reference_radius) +
             ", must be >= 0, or -1 to choose it from the data");
  }
  if (!(o.reference_quantile > 0.0f && o.reference_quantile <= 1.0f)) {
    fail(Status::invalid_argument, api,
         "mask_options.reference_quantile = " + show(o.reference_quantile) + ", must be in (0, 1]");
  }
  if (!(o.rate_lo >= 0.0f && o.rate_lo < o.rate_hi && o.rate_hi <= 1.0f)) {
    fail(Status::invalid_argument, api,
         "mask_options.rate_lo = " + show(o.rate_lo) + ", rate_hi = " + show(o.rate_hi) +
             ": need 0 <= rate_lo < rate_hi <= 1");
  }
  if (!(o.min_value >= 0.0f && o.min_value <= 1.0f)) {
    fail(Status::invalid_argument, api,
         "mask_options.min_value = " + show(o.min_value) + ", must be in [0, 1]");
  }
  if (o.min_count < 0) {
    fail(Status::invalid_argument, api,
         "mask_options.min_count = " + std::to_string(o.min_count) + ", must be >= 0");
  }
}

// Sides in [1, 2^31) whose counts ((cap + 2) 8-byte counts per pixel at most) fit in 2^46 bytes.
bool valid_plane_size(int64_t height, int64_t width) {
  if (height < 1 || width < 1 || height > INT32_MAX || width > INT32_MAX) return false;
  return static_cast<double>(height) * static_cast<double>(width) * (kMaskDistanceCap + 2) * 8.0 <=
         0x1p46;
}

void check_plane_size(const char* api, int64_t height, int64_t width) {
  if (!valid_plane_size(height, width)) {
    detail::fail(Status::shape, api,
                 "height = " + std::to_string(height) + ", width = " + std::to_string(width) +
                     ": each must be in [1, 2^31) and the counts must fit in memory");
  }
}

bool same_options(const MaskOptions& a, const MaskOptions& b) {
  return a.reference_radius == b.reference_radius && a.reference_quantile == b.reference_quantile &&
         a.rate_lo == b.rate_lo && a.rate_hi == b.rate_hi && a.min_value == b.min_value &&
         a.min_count == b.min_count;
}

// Little-endian writer and bounds-checked reader of the saved form.
struct Writer {
  std::vector<uint8_t> bytes;
  void u64(uint64_t v) {
    for (int k = 0; k < 8; ++k)
      bytes.push_back(static_cast<uint8_t>(v >> (8 * k)));
  }
  void u32(uint32_t v) {
    for (int k = 0; k < 4; ++k)
      bytes.push_back(static_cast<uint8_t>(v >> (8 * k)));
  }
  void f32(float v) {
    uint32_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    u32(bits);
  }
};

struct Reader {
  const uint8_t* data;
  size_t size, at = 0;
  const char* api;
  [[noreturn]] void truncated(const char* what) const {
    detail::fail(Status::invalid_argument, api,
                 std::string("buffer is truncated or not an estimator: no room for ") + what +
                     " at byte " + std::to_string(at) + " of " + std::to_string(size));
  }
  uint64_t u64(const char* what) {
    if (size - at < 8) truncated(what);
    uint64_t v = 0;
    for (int k = 0; k < 8; ++k)
      v |= static_cast<uint64_t>(data[at + k]) << (8 * k);
    at += 8;
    return v;
  }
  uint32_t u32(const char* what) {
    if (size - at < 4) truncated(what);
    uint32_t v = 0;
    for (int k = 0; k < 4; ++k)
      v |= static_cast<uint32_t>(data[at + k]) << (8 * k);
    at += 4;
    return v;
  }
  float f32(const char* what) {
    const uint32_t bits = u32(what);
    float v;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }
};

// FNV-1a, 64 bits: detects corruption (not tampering).
uint64_t checksum(const uint8_t* data, size_t size) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (size_t k = 0; k < size; ++k) {
    h ^= data[k];
    h *= 0x100000001b3ull;
  }
  return h;
}

}  // namespace

struct MaskEstimator::State {
  MaskOptions options;
  int64_t height = 0, width = 0;
  int64_t transitions = 0;
  // Bins per pixel of `violations`: with r_ref given, one (violations at r_ref); with r_ref = -1,
  // kMaskDistanceCap + 1: the violation distance d = 1..cap in bin d - 1; d > cap, and an edge
  // with no edge at all in the other frame (a violation at every r), in the last.
  int64_t bins = 1;
  std::vector<uint64_t> edges;       // e[p]
  std::vector<uint64_t> violations;  // height * width * bins
  RadiusHistogram radii;             // r_t without a mask, for r_ref = -1

  State(const MaskOptions& o, int64_t h, int64_t w)
      : options(o), height(h), width(w), bins(o.reference_radius >= 0 ? 1 : kMaskDistanceCap + 1) {
    try {
      edges.assign(static_cast<size_t>(h * w), 0);
      violations.assign(static_cast<size_t>(h * w * bins), 0);
    } catch (const std::bad_alloc&) {
      throw Error(Status::out_of_memory, "lol::MaskEstimator: could not allocate the counts");
    }
  }
};

MaskEstimator::MaskEstimator(const MaskOptions& options, int64_t height, int64_t width) {
  constexpr const char* api = "lol::MaskEstimator";
  check_mask_options(api, options);
  check_plane_size(api, height, width);
  state_ = std::make_unique<State>(options, height, width);
}

MaskEstimator::MaskEstimator(std::unique_ptr<State> state) : state_(std::move(state)) {}
MaskEstimator::~MaskEstimator() = default;
MaskEstimator::MaskEstimator(MaskEstimator&&) noexcept = default;
MaskEstimator& MaskEstimator::operator=(MaskEstimator&&) noexcept = default;
MaskEstimator::MaskEstimator(const MaskEstimator& other)
    : state_(other.state_ ? std::make_unique<State>(*other.state_) : nullptr) {}
MaskEstimator& MaskEstimator::operator=(const MaskEstimator& other) {
  if (this != &other) state_ = other.state_ ? std::make_unique<State>(*other.state_) : nullptr;
  return *this;
}

namespace {
// A moved-from estimator holds no state: it may be assigned to or destroyed, any other use throws.
template <class S>
S& live(const std::unique_ptr<S>& state, const char* api, const char* which) {
  if (!state) {
    detail::fail(Status::invalid_argument, api,
                 std::string(which) + " was moved from: assign an estimator to it first");
  }
  return *state;
}
}  // namespace

int64_t MaskEstimator::height() const {
  return live(state_, "lol::MaskEstimator::height", "the estimator").height;
}
int64_t MaskEstimator::width() const {
  return live(state_, "lol::MaskEstimator::width", "the estimator").width;
}
int64_t MaskEstimator::transitions() const {
  return live(state_, "lol::MaskEstimator::transitions", "the estimator").transitions;
}
const MaskOptions& MaskEstimator::options() const {
  return live(state_, "lol::MaskEstimator::options", "the estimator").options;
}

void MaskEstimator::add(const Options& options, const Shape& shape, const float* prev,
                        const float* next) {
  constexpr const char* api = "lol::MaskEstimator::add";
  State& s = live(state_, api, "the estimator");
  detail::check_options(api, options);
  const int64_t count = detail::check_shape(api, shape);
  if (shape.height != s.height || shape.width != s.width) {
    detail::fail(Status::shape, api,
                 "shape.height = " + std::to_string(shape.height) +
                     ", shape.width = " + std::to_string(shape.width) + ": the estimator counts (" +
                     std::to_string(s.height) + ", " + std::to_string(s.width) + ") planes");
  }
  detail::check_not_null(api, prev, "prev");
  detail::check_not_null(api, next, "next");
  if (options.check_finite) {
    detail::check_frame(api, prev, count, "prev");
    detail::check_frame(api, next, count, "next");
  }

  const int64_t h = s.height, w = s.width, n = h * w, channels = shape.channels;
  const detail::Planes planes(shape);
  const int32_t full = static_cast<int32_t>(h > w ? h : w);  // r_t's cap: max(H, W)
  const int32_t given = s.options.reference_radius;
  const int64_t batch = shape.batch;
  int64_t transitions = 0;
  if (__builtin_add_overflow(s.transitions, batch, &transitions)) {
    detail::fail(Status::invalid_argument, api, "the transition count would exceed 2^63 - 1");
  }
  const int workers = detail::worker_count(options.num_threads, batch);
  // Per worker, one plane's buffers; per sample, the largest violation distance of each pixel
  // over the channels and whether the pixel is an edge of prev or next in some channel. All is
  // computed first and committed after: a failure leaves the estimator as it was.
  const detail::Workspace ws(api, workers, {detail::TransitionPlane::slots(h, w)});
  const detail::Workspace per_sample(api, 1, {2 * n * batch});
  std::vector<int32_t> radius(static_cast<size_t>(batch));
  const auto params = detail::edge_params(options);
  const auto& k = detail::kernels();
  detail::parallel_for(batch, workers, [&](int64_t b, int worker) {
    detail::TransitionPlane t(ws.get(worker), h, w);
    int32_t* distance = per_sample.get_int(0) + 2 * n * b;
    int32_t* edge = distance + n;
    for (int64_t p = 0; p < n; ++p)
      distance[p] = edge[p] = 0;
    int32_t r_t = 0;
    for (int64_t c = 0; c < channels; ++c) {
      t.compute(k, params, planes, prev, next, b * channels + c, full, true, true);
      for (int64_t p = 0; p < n; ++p) {
        const bool on_prev = t.e_prev[p] > 0.0f, on_next = t.e_next[p] > 0.0f;
        int32_t d = 0;
        if (on_next) {
          d = t.to_prev[p];
          r_t = d > r_t ? d : r_t;  // the exact radius (quantile 1), without a mask
        }
        if (on_prev && t.to_next[p] > d) d = t.to_next[p];
        distance[p] = d > distance[p] ? d : distance[p];
        edge[p] |= on_prev || on_next;
      }
    }
    radius[static_cast<size_t>(b)] = r_t;
  });
  RadiusHistogram radii = s.radii;
  if (given < 0) radii.add(radius.data(), batch);
  // Commit: integer adds, in sample order (any order gives the same counts).
  for (int64_t b = 0; b < batch; ++b) {
    const int32_t* distance = per_sample.get_int(0) + 2 * n * b;
    const int32_t* edge = distance + n;
    for (int64_t p = 0; p < n; ++p) {
      s.edges[p] += static_cast<uint64_t>(edge[p]);
      // d = full only when the other frame has no edge in that channel (real distances are at
      // most max(H, W) - 1): Dilate_r of an empty support is empty, a violation at every r.
      const int32_t d = distance[p];
      const bool no_source = d >= full;
      if (given >= 0) {
        s.violations[p] += d > given || no_source;
      } else if (d > 0) {
        const int64_t bin = (d > kMaskDistanceCap || no_source ? kMaskDistanceCap + 1 : d) - 1;
        ++s.violations[p * s.bins + bin];
      }
    }
  }
  s.radii = std::move(radii);
  s.transitions = transitions;
}

void MaskEstimator::merge(const MaskEstimator& other) {
  constexpr const char* api = "lol::MaskEstimator::merge";
  State& s = live(state_, api, "the estimator");
  const State& o = live(other.state_, api, "other");
  if (this == &other)
    detail::fail(Status::invalid_argument, api, "cannot merge an estimator into itself");
  if (o.height != s.height || o.width != s.width) {
    detail::fail(Status::shape, api,
                 "estimators of (" + std::to_string(s.height) + ", " + std::to_string(s.width) +
                     ") and (" + std::to_string(o.height) + ", " + std::to_string(o.width) +
                     ") planes cannot be merged");
  }
  if (!same_options(s.options, o.options)) {
    detail::fail(Status::invalid_argument, api,
                 "estimators with different options cannot be merged");
  }
  // Everything that can fail comes first, so a failed merge leaves `into` as it was. Every count
  // is at most its estimator's transition count, so no sum below overflows once this one does not.
  int64_t transitions = 0;
  if (__builtin_add_overflow(s.transitions, o.transitions, &transitions)) {
    detail::fail(Status::invalid_argument, api, "the transition count would exceed 2^63 - 1");
  }
  RadiusHistogram radii = s.radii;  // may throw (no memory): nothing changed yet
  radii.merge(o.radii);
  for (size_t p = 0; p < s.edges.size(); ++p)
    s.edges[p] += o.edges[p];
  for (size_t p = 0; p < s.violations.size(); ++p)
    s.violations[p] += o.violations[p];
  s.radii = std::move(radii);
  s.transitions = transitions;
}

std::vector<float> MaskEstimator::finalize(int32_t* reference_radius) const {
  const State& s = live(state_, "lol::MaskEstimator::finalize", "the estimator");
  int32_t r = s.options.reference_radius;
  if (r < 0) {
    r = s.radii.quantile(s.options.reference_quantile);
    if (r > kMaskDistanceCap) r = kMaskDistanceCap;
  }
  const int64_t n = s.height * s.width;
  std::vector<float> mask(static_cast<size_t>(n));
  const double lo = s.options.rate_lo, hi = s.options.rate_hi;
  for (int64_t p = 0; p < n; ++p) {
    const uint64_t e = s.edges[p];
    if (e == 0 || e < static_cast<uint64_t>(s.options.min_count)) {
      mask[p] = 1.0f;
      continue;
    }
    uint64_t v = 0;
    if (s.options.reference_radius >= 0) {
      v = s.violations[p];
    } else {
      // Violations at r: distance > r, i.e. bins r .. cap (bin d - 1 holds distance d).
      for (int64_t bin = r; bin < s.bins; ++bin)
        v += s.violations[p * s.bins + bin];
    }
    const double rate = static_cast<double>(v) / static_cast<double>(e);
    double m = 1.0 - (rate - lo) / (hi - lo);
    m = m < s.options.min_value ? s.options.min_value : (m > 1.0 ? 1.0 : m);
    mask[p] = static_cast<float>(m);
  }
  if (reference_radius) *reference_radius = r;
  return mask;
}

std::vector<uint8_t> MaskEstimator::save() const {
  const State& s = live(state_, "lol::MaskEstimator::save", "the estimator");
  Writer out;
  const int32_t largest = s.radii.bins().empty() ? -1 : s.radii.bins().rbegin()->first;
  out.bytes.reserve(96 +
                    8 * (s.edges.size() + s.violations.size() + static_cast<size_t>(largest + 1)));
  out.bytes.insert(out.bytes.end(), kMagic, kMagic + 8);
  out.u32(kFormatVersion);
  out.u32(0);  // flags, reserved
  out.u64(static_cast<uint64_t>(s.height));
  out.u64(static_cast<uint64_t>(s.width));
  out.u32(static_cast<uint32_t>(s.options.reference_radius));
  out.f32(s.options.reference_quantile);
  out.f32(s.options.rate_lo);
  out.f32(s.options.rate_hi);
  out.f32(s.options.min_value);
  out.u64(static_cast<uint64_t>(s.options.min_count));
  out.u64(static_cast<uint64_t>(s.transitions));
  for (uint64_t e : s.edges)
    out.u64(e);
  for (uint64_t v : s.violations)
    out.u64(v);
  // Radii 0 .. the largest seen (<= max(H, W)), densely; nothing after the last non-empty bin,
  // so equal counts always save to equal bytes.
  out.u64(static_cast<uint64_t>(largest + 1));
  for (int32_t r = 0; r <= largest; ++r)
    out.u64(static_cast<uint64_t>(s.radii.count(r)));
  out.u64(checksum(out.bytes.data(), out.bytes.size()));
  return out.bytes;
}

MaskEstimator MaskEstimator::load(const void* buffer, size_t size) {
  constexpr const char* api = "lol::MaskEstimator::load";
  detail::check_not_null(api, buffer, "buffer");
  const auto* bytes = static_cast<const uint8_t*>(buffer);
  auto corrupt = [&](const std::string& why) -> void {
    detail::fail(Status::invalid_argument, api, why);
  };
  if (size < 8 || std::memcmp(bytes, kMagic, 8) != 0) {
    corrupt("buffer does not start with the estimator's magic \"LOLMASK\"");
  }
  // The checksum first: whatever follows is then known to be what save() wrote.
  if (size < 16) corrupt("buffer of " + std::to_string(size) + " bytes is truncated");
  Reader tail{bytes, size, size - 8, api};
  if (checksum(bytes, size - 8) != tail.u64("the checksum")) {
    corrupt("checksum mismatch: the buffer is truncated or corrupted");
  }
  Reader in{bytes, size - 8, 8, api};
  const uint32_t version = in.u32("the version");
  if (version != kFormatVersion) {
    corrupt("format version " + std::to_string(version) + " is not supported (this library reads " +
            std::to_string(kFormatVersion) + ")");
  }
  const uint32_t flags = in.u32("the flags");
  if (flags != 0) corrupt("flags = " + std::to_string(flags) + ": no flags are defined");
  const uint64_t height_bits = in.u64("the height"), width_bits = in.u64("the width");
  if (height_bits > INT32_MAX || width_bits > INT32_MAX ||
      !valid_plane_size(static_cast<int64_t>(height_bits), static_cast<int64_t>(width_bits))) {
    corrupt("the header's height = " + std::to_string(height_bits) +
            ", width = " + std::to_string(width_bits) + " are not an estimator's sizes");
  }
  const auto height = static_cast<int64_t>(height_bits);
  const auto width = static_cast<int64_t>(width_bits);
  MaskOptions o;
  o.reference_radius = static_cast<int32_t>(in.u32("the reference radius"));
  o.reference_quantile = in.f32("the reference quantile");
  o.rate_lo = in.f32("rate_lo");
  o.rate_hi = in.f32("rate_hi");
  o.min_value = in.f32("min_value");
  o.min_count = static_cast<int64_t>(in.u64("min_count"));
  check_mask_options(api, o);
  const auto transitions = static_cast<int64_t>(in.u64("the transition count"));
  if (transitions < 0) corrupt("the transition count is negative");
  const int64_t bins = o.reference_radius >= 0 ? 1 : kMaskDistanceCap + 1;
  const uint64_t counts = static_cast<uint64_t>(height * width) * static_cast<uint64_t>(1 + bins);
  if ((in.size - in.at) / 8 < counts) corrupt("buffer is truncated: the counts do not fit");
  auto state = std::make_unique<State>(o, height, width);
  // No pixel counts more events than there were transitions (this also keeps merges in range).
  const auto limit = static_cast<uint64_t>(transitions);
  for (auto& e : state->edges) {
    e = in.u64("an edge count");
    if (e > limit) corrupt("an edge count exceeds the transition count");
  }
  for (auto& v : state->violations) {
    v = in.u64("a violation count");
    if (v > limit) corrupt("a violation count exceeds the transition count");
  }
  const uint64_t radii = in.u64("the radius histogram's size");
  if ((in.size - in.at) % 8 != 0 || (in.size - in.at) / 8 != radii) {
    corrupt("the radius histogram's size does not match the buffer");
  }
  if (radii > static_cast<uint64_t>(height > width ? height : width) + 1) {
    corrupt("the radius histogram holds radii beyond max(height, width)");
  }
  int64_t radius_total = 0;
  for (uint64_t r = 0; r < radii; ++r) {
    const auto c = static_cast<int64_t>(in.u64("a radius count"));
    if (c < 0 || c > transitions - radius_total) {
      corrupt("the radius counts exceed the transition count");
    }
    if (r + 1 == radii && c == 0) corrupt("the radius histogram ends with an empty bin");
    state->radii.add_repeated(static_cast<int32_t>(r), c);
    radius_total += c;
  }
  if (o.reference_radius < 0 && radius_total != transitions) {
    corrupt("the transition count does not match the radius histogram");
  }
  state->transitions = transitions;
  return MaskEstimator(std::move(state));
}

}  // namespace lol
