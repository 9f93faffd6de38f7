// Per-worker scratch memory, allocated before any work starts so that an allocation failure
// (Status::out_of_memory) happens before any output is written.
#pragma once

#include <cstdint>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include "check.hpp"

namespace lol::detail {

class Workspace {
 public:
  // `parts` are counts of floats; their sum is what each worker gets.
  Workspace(const char* api, int workers, std::initializer_list<int64_t> parts) {
    double total = 0.0;
    for (int64_t part : parts)
      total += static_cast<double>(part);
    // 2^58 floats is far beyond any machine; beyond it int64 arithmetic could overflow.
    if (total * workers > 0x1p58) fail_size(api, total * workers);
    floats_ = 0;
    for (int64_t part : parts)
      floats_ += part;
    buffers_.reserve(static_cast<size_t>(workers));
    for (int w = 0; w < workers; ++w) {
      buffers_.emplace_back(
          new (std::nothrow) float[static_cast<size_t>(floats_ > 0 ? floats_ : 1)]);
      if (!buffers_.back()) fail_size(api, static_cast<double>(floats_) * workers);
    }
  }
  float* get(int worker) const { return buffers_[static_cast<size_t>(worker)].get(); }

 private:
  [[noreturn]] static void fail_size(const char* api, double floats) {
    fail(Status::out_of_memory, api,
         "could not allocate a workspace of " + show(floats * sizeof(float)) + " bytes");
  }
  int64_t floats_ = 0;
  std::vector<std::unique_ptr<float[]>> buffers_;
};

}  // namespace lol::detail
