// lol_mask_estimator_load with fuzzed buffers. The first byte chooses what to do: bit 0 fixes
// the checksum (so that mutations reach the parser behind it), bit 1 merges a second copy into
// the loaded estimator, bit 2 adds a transition to it; the rest is the buffer, copied to memory
// of exactly its size (ASan sees any read past it). Checks: no sanitizer report; a failure
// leaves out untouched and names the function; a loaded estimator saves to exactly the bytes it
// came from, finalizes to M in [0, 1], and a merge or add that is refused (counts that would
// overflow) changes nothing.
#include "fuzz_common.hpp"
#include "saved_estimator_bytes.hpp"  // tests/

using namespace lol_fuzz;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const uint8_t mode = data[0];
  std::vector<uint8_t> buffer(data + 1, data + size);
  if ((mode & 1) && buffer.size() >= 16) {
    lol_saved::Reseal(buffer);
  }
  // Exactly the buffer's size on the heap (an empty one is a valid pointer with size 0).
  std::vector<uint8_t> exact(buffer.begin(), buffer.end());
  exact.shrink_to_fit();
  const uint8_t* bytes = exact.empty() ? data : exact.data();

  lol_mask_estimator* const sentinel = reinterpret_cast<lol_mask_estimator*>(&buffer);
  lol_mask_estimator* e = sentinel;
  const int status = lol_mask_estimator_load(bytes, exact.size(), &e);
  check_status(status, "lol_mask_estimator_load");
  if (status != LOL_OK) {
    require(e == sentinel, "a failed load wrote out");
    return 0;
  }
  require(save(e) == buffer, "a loaded estimator saves to other bytes");
  const uint64_t height = lol_saved::GetU64(buffer, lol_saved::kAtHeight),
                 width = lol_saved::GetU64(buffer, lol_saved::kAtWidth);
  const uint64_t transitions = lol_saved::GetU64(buffer, lol_saved::kAtTransitions);
  std::vector<float> mask = sentinels(static_cast<int64_t>(height * width));
  int32_t r = INT32_MIN;
  require(lol_mask_estimator_finalize(e, mask.data(), &r) == LOL_OK, "finalize failed");
  for (float m : mask)
    require(m >= 0.0f && m <= 1.0f, "M outside [0, 1]", std::to_string(m));
  require(r >= 0, "a negative r_ref");

  if (mode & 2) {
    lol_mask_estimator* copy = nullptr;
    require(lol_mask_estimator_load(bytes, exact.size(), &copy) == LOL_OK, "a second load failed");
    const int merged = lol_mask_estimator_merge(e, copy);
    check_status(merged, "lol_mask_estimator_merge");
    const bool fits = transitions <= static_cast<uint64_t>(INT64_MAX) - transitions;
    require((merged == LOL_OK) == fits, "merge refused a sum that fits, or took one that does not");
    if (merged == LOL_OK) {
      require(lol_saved::GetU64(save(e), lol_saved::kAtTransitions) == 2 * transitions,
              "merge did not add the transition counts");
    } else {
      require(save(e) == buffer, "a refused merge changed the estimator");
    }
    lol_mask_estimator_destroy(copy);
  }
  if ((mode & 4) && height * width <= 4096) {
    const std::vector<uint8_t> before = save(e);
    const lol_shape s = {1, 1, static_cast<int64_t>(height), static_cast<int64_t>(width),
                         LOL_LAYOUT_NCHW};
    const std::vector<float> frame(static_cast<size_t>(height * width), 0.0f);
    const int added = lol_mask_estimator_add(e, nullptr, &s, frame.data(), frame.data());
    check_status(added, "lol_mask_estimator_add");
    if (added != LOL_OK) require(save(e) == before, "a refused add changed the estimator");
  }
  lol_mask_estimator_destroy(e);
  return 0;
}
