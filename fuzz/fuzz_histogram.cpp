// The radius histogram: a fuzzed sequence of add (fuzzed radii and counts, some no buffer can
// hold), merge (including into itself), quantile (fuzzed q) and total on two histograms, checked
// against a model (a std::map) after every step. Checks: no sanitizer report; a failure changes
// nothing and names the function; totals are the model's; a quantile is a radius that was
// added (0 when empty), q = 1 gives the largest.
#include <map>

#include "fuzz_common.hpp"

using namespace lol_fuzz;

namespace {

struct Model {
  std::map<int32_t, int64_t> bins;
  int64_t total = 0;
};

void check_against(const lol_radius_histogram* h, const Model& m) {
  int64_t total = -1;
  require(lol_radius_histogram_total(h, &total) == LOL_OK, "total failed");
  require(total == m.total, "total differs from the model", std::to_string(total));
  int32_t largest = -1;
  require(lol_radius_histogram_quantile(h, 1.0f, &largest) == LOL_OK, "quantile(1) failed");
  require(largest == (m.bins.empty() ? 0 : m.bins.rbegin()->first), "quantile(1) is not the max");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Input in(data, size);
  lol_radius_histogram* h[2] = {nullptr, nullptr};
  Model model[2];
  for (auto& p : h)
    require(lol_radius_histogram_create(&p) == LOL_OK, "create failed");
  for (int step = 0; step < 32 && in.remaining() > 0; ++step) {
    const uint8_t what = in.byte();
    const int a = what & 1, b = (what >> 1) & 1;
    switch ((what >> 2) % 4) {
      case 0: {  // add
        const uint8_t how = in.byte();
        int64_t count = how % 24;
        std::vector<int32_t> radii(static_cast<size_t>(count));
        for (int32_t& r : radii)
          r = (in.byte() & 3) == 3 ? in.i32() : static_cast<int32_t>(in.byte() % 40);
        const int32_t* radii_arg = radii.data();
        bool must_fail = false;
        if (how >= 250) {  // counts no buffer holds, or negative: refused before reading
          static const int64_t hostile[] = {-1,        INT64_MIN,        int64_t{1} << 55,
                                            INT64_MAX, int64_t{1} << 62, -2};
          count = hostile[how - 250];
          radii_arg = radii.data();
          must_fail = true;
        } else if (how >= 240 && count > 0) {
          radii_arg = nullptr;
          must_fail = true;
        }
        const int status = lol_radius_histogram_add(h[a], radii_arg, count);
        check_status(status, "lol_radius_histogram_add");
        bool any_negative = false;
        for (int64_t k = 0; k < count && !must_fail; ++k)
          any_negative = any_negative || radii[static_cast<size_t>(k)] < 0;
        require((status == LOL_OK) == (!must_fail && !any_negative),
                "add accepted bad radii or refused good ones");
        if (status == LOL_OK) {
          for (int64_t k = 0; k < count; ++k)
            ++model[a].bins[radii[static_cast<size_t>(k)]];
          model[a].total += count;
        }
        break;
      }
      case 1: {  // merge, b into a (a == b must be refused)
        const int status = lol_radius_histogram_merge(h[a], h[b]);
        check_status(status, "lol_radius_histogram_merge");
        require((status == LOL_OK) == (a != b), "merge into itself accepted, or a merge refused");
        if (status == LOL_OK) {
          for (const auto& [r, c] : model[b].bins)
            model[a].bins[r] += c;
          model[a].total += model[b].total;
        }
        break;
      }
      case 2: {  // quantile
        const float q = in.number(0.0f, 1.0f);
        int32_t r = INT32_MIN;
        const int status = lol_radius_histogram_quantile(h[a], q, &r);
        check_status(status, "lol_radius_histogram_quantile");
        require((status == LOL_OK) == (q > 0.0f && q <= 1.0f), "q's range is not (0, 1]");
        if (status != LOL_OK) {
          require(r == INT32_MIN, "a failed quantile wrote radius");
        } else if (model[a].total == 0) {
          require(r == 0, "an empty histogram's quantile is not 0");
        } else {
          require(model[a].bins.count(r) == 1, "a quantile that is no added radius");
        }
        break;
      }
      default: {  // null handles and outputs
        int64_t total = 0;
        int32_t r = 0;
        require(lol_radius_histogram_total(nullptr, &total) == LOL_ERR_INVALID_ARGUMENT &&
                    lol_radius_histogram_total(h[a], nullptr) == LOL_ERR_INVALID_ARGUMENT &&
                    lol_radius_histogram_quantile(nullptr, 0.5f, &r) == LOL_ERR_INVALID_ARGUMENT &&
                    lol_radius_histogram_merge(nullptr, h[b]) == LOL_ERR_INVALID_ARGUMENT &&
                    lol_radius_histogram_add(nullptr, nullptr, 0) == LOL_ERR_INVALID_ARGUMENT,
                "a null handle was accepted");
        break;
      }
    }
    check_against(h[0], model[0]);
    check_against(h[1], model[1]);
  }
  for (auto* p : h)
    lol_radius_histogram_destroy(p);
  return 0;
}
