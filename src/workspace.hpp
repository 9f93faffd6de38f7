// Per-worker scratch memory. Blocks come from a process-wide pool and go back to it when the
// Workspace ends, so steady-state calls allocate nothing (and take no page faults). Everything is
// acquired before any work starts: an allocation failure (Status::out_of_memory) happens before
// any output is written.
#pragma once

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <vector>

namespace lol::detail {

class Workspace {
 public:
  // `parts` are counts of 4-byte slots (float or int32); each worker gets their sum.
  Workspace(const char* api, int workers, std::initializer_list<int64_t> parts);
  ~Workspace();
  Workspace(const Workspace&) = delete;
  Workspace& operator=(const Workspace&) = delete;

  // Worker w's block, 64-byte aligned, as floats or as int32s.
  float* get(int worker) const { return static_cast<float*>(block(worker).data); }
  int32_t* get_int(int worker) const { return static_cast<int32_t*>(block(worker).data); }

  struct Block {
    void* data = nullptr;
    size_t bytes = 0;
  };

 private:
  // The blocks live inline for up to kInline workers, so that a call allocates nothing; more
  // workers (a num_threads beyond the cores) take a vector.
  static constexpr int kInline = 64;
  const Block& block(int worker) const {
    return worker < kInline ? inline_[worker] : more_[static_cast<size_t>(worker - kInline)];
  }
  void release() noexcept;
  Block inline_[kInline];
  std::vector<Block> more_;
  int count_ = 0;
};

}  // namespace lol::detail
