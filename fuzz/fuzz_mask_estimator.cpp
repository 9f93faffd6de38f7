// The static-mask estimator: create with fuzzed options and sizes, then a fuzzed sequence of add
// (fuzzed shapes, edge options and data), merge (same or other options and sizes), finalize and
// save / load on two estimators. Checks: no sanitizer report; a failure changes nothing (the
// saved bytes are the same) and names the function; the transition count is what was added; M
// is in [m_min, 1]; r_ref is the given one or in [0, 32]; save -> load -> save gives the same
// bytes and the loaded estimator the same M.
#include "fuzz_common.hpp"

using namespace lol_fuzz;

namespace {

uint64_t transitions(const std::vector<uint8_t>& saved) {
  uint64_t v = 0;
  for (int k = 0; k < 8; ++k)
    v |= static_cast<uint64_t>(saved[60 + static_cast<size_t>(k)]) << (8 * k);
  return v;
}

lol_mask_options mask_options(Input& in) {
  lol_mask_options o;
  lol_mask_options_default(&o);
  const uint8_t how = in.byte();
  if (how >= 4) {
    o.reference_radius = in.integer(-1, 6);
    o.reference_quantile = in.number(0.0f, 1.0f);
    o.rate_lo = in.number(0.0f, 0.2f);
    o.rate_hi = in.number(0.1f, 1.0f);
    o.min_value = in.number(0.0f, 1.0f);
    o.min_count = in.byte() < 240 ? in.byte() % 12 : in.i64();
  }
  if (how == 1) o.struct_size = in.u32();
  return o;
}

struct Estimator {
  lol_mask_estimator* handle = nullptr;
  lol_mask_options options;
  int64_t height = 0, width = 0;
};

// The library's contract for an estimator's size: sides in [1, 2^31), and its counts (34 8-byte
// counts per pixel at most) within 2^46 bytes.
bool valid_size(int64_t h, int64_t w) {
  return h >= 1 && w >= 1 && h <= INT32_MAX && w <= INT32_MAX &&
         static_cast<double>(h) * static_cast<double>(w) * 34.0 * 8.0 <= 0x1p46;
}

bool create(Input& in, Estimator& e) {
  e.options = mask_options(in);
  e.height = in.size(12);
  e.width = in.size(12);
  const bool valid = valid_size(e.height, e.width);
  if (valid && e.height * e.width > 4096) return false;  // a valid estimator too big to fuzz with
  lol_mask_estimator* out = reinterpret_cast<lol_mask_estimator*>(&e);  // a sentinel
  const int status = lol_mask_estimator_create(&e.options, e.height, e.width, &out);
  check_status(status, "lol_mask_estimator_create");
  if (status != LOL_OK) {
    require(out == reinterpret_cast<lol_mask_estimator*>(&e), "a failed create wrote out");
    return false;
  }
  require(valid, "create accepted a size no estimator can have");
  e.handle = out;
  return true;
}

void check_finalize(const Estimator& e) {
  std::vector<float> mask = sentinels(e.height * e.width);
  int32_t r = INT32_MIN;
  require(lol_mask_estimator_finalize(e.handle, mask.data(), &r) == LOL_OK, "finalize failed");
  for (float m : mask) {
    require(m >= e.options.min_value && m <= 1.0f, "M outside [m_min, 1]", std::to_string(m));
  }
  if (e.options.reference_radius >= 0) {
    require(r == e.options.reference_radius, "r_ref is not the given one");
  } else {
    require(r >= 0 && r <= 32, "r_ref outside [0, 32]", std::to_string(r));
  }
  // The saved form loads to the same counts and the same M.
  const std::vector<uint8_t> bytes = save(e.handle);
  lol_mask_estimator* loaded = nullptr;
  require(lol_mask_estimator_load(bytes.data(), bytes.size(), &loaded) == LOL_OK,
          "a saved estimator does not load");
  require(save(loaded) == bytes, "save -> load -> save changed the bytes");
  std::vector<float> again(mask.size());
  int32_t r2 = INT32_MIN;
  require(lol_mask_estimator_finalize(loaded, again.data(), &r2) == LOL_OK && r2 == r &&
              same_bits(again, mask),
          "the loaded estimator gives another M");
  lol_mask_estimator_destroy(loaded);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Input in(data, size);
  Estimator e[2];
  if (!create(in, e[0])) return 0;
  if (in.flag()) {
    e[1] = e[0];  // same options and sizes (merges must work)
    e[1].handle = nullptr;
    require(
        lol_mask_estimator_create(&e[1].options, e[1].height, e[1].width, &e[1].handle) == LOL_OK,
        "a second create with the same arguments failed");
  } else if (!create(in, e[1])) {
    lol_mask_estimator_destroy(e[0].handle);
    return 0;
  }

  for (int step = 0; step < 8 && in.remaining() > 0; ++step) {
    const uint8_t what = in.byte();
    const int a = what & 1, b = (what >> 1) & 1;
    Estimator& into = e[a];
    const std::vector<uint8_t> before = save(into.handle);
    int status = LOL_OK;
    switch ((what >> 2) % 3) {
      case 0: {  // add
        const lol_options o = options(in, nullptr);
        Shape s = shape(in, 2, 2, 12);
        if (in.byte() < 224) {  // usually the estimator's size
          s.shape.height = into.height;
          s.shape.width = into.width;
          s.count = valid_count(s.shape.batch, s.shape.channels, s.shape.height, s.shape.width);
        }
        if (!s.callable()) break;
        std::vector<float> prev(static_cast<size_t>(s.storage())),
            next(static_cast<size_t>(s.storage()));
        fill(in, prev, o.value_lo, o.value_hi, nullptr);
        fill(in, next, o.value_lo, o.value_hi, nullptr);
        status = lol_mask_estimator_add(into.handle, &o, &s.shape, prev.data(), next.data());
        check_status(status, "lol_mask_estimator_add");
        if (s.must_fail()) require(status != LOL_OK, "add accepted a shape it must refuse");
        if (status == LOL_OK) {
          require(s.shape.height == into.height && s.shape.width == into.width,
                  "add accepted planes of another size");
          require(transitions(save(into.handle)) ==
                      transitions(before) + static_cast<uint64_t>(s.shape.batch),
                  "add did not count its transitions");
        }
        break;
      }
      case 1: {  // merge b into a
        status = lol_mask_estimator_merge(into.handle, e[b].handle);
        check_status(status, "lol_mask_estimator_merge");
        if (a == b) require(status != LOL_OK, "merged an estimator into itself");
        if (status == LOL_OK) {
          require(transitions(save(into.handle)) ==
                      transitions(before) + transitions(save(e[b].handle)),
                  "merge did not add the transition counts");
        }
        break;
      }
      default:
        check_finalize(into);
        break;
    }
    const std::vector<uint8_t> after = save(into.handle);
    if (status != LOL_OK) require(after == before, "a failed call changed the estimator");
    if (after != before) {
      require(transitions(after) != transitions(before), "counts changed without transitions");
    }
  }
  check_finalize(e[0]);
  check_finalize(e[1]);
  lol_mask_estimator_destroy(e[0].handle);
  lol_mask_estimator_destroy(e[1].handle);
  return 0;
}
