#include "workspace.hpp"

#include <mutex>
#include <new>
#include <string>
#include <thread>

#include "check.hpp"

// Under AddressSanitizer a block taken again from the pool has the bytes beyond this call's size
// poisoned: a kernel that overruns its workspace then fails the ASan tests even when an earlier,
// larger call left the block big enough to hide it (how a scratch sized too small for the SSE2
// target's van Herk went unseen).
#if defined(__SANITIZE_ADDRESS__)
#define LOL_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define LOL_ASAN 1
#endif
#endif
#ifdef LOL_ASAN
#include <sanitizer/asan_interface.h>
#endif

namespace lol::detail {
namespace {

constexpr std::align_val_t kAlignment{64};

// Free blocks, kept for the next call. Bounded, so that a one-off huge call does not pin memory
// forever: beyond kMaxBlocks or kMaxBytes the largest-kept blocks are released.
class Pool {
 public:
  Pool() { free_.reserve(kMaxBlocks + 1); }

  Workspace::Block take(size_t bytes) {
    {
      const std::lock_guard<std::mutex> guard(lock_);
      size_t best = free_.size();
      for (size_t k = 0; k < free_.size(); ++k) {
        if (free_[k].bytes >= bytes &&
            (best == free_.size() || free_[k].bytes < free_[best].bytes)) {
          best = k;
        }
      }
      if (best != free_.size()) {
        const Workspace::Block block = free_[best];
        free_.erase(free_.begin() + static_cast<std::ptrdiff_t>(best));
        kept_ -= block.bytes;
#ifdef LOL_ASAN
        ASAN_POISON_MEMORY_REGION(static_cast<char*>(block.data) + bytes, block.bytes - bytes);
#endif
        return block;
      }
    }
    void* data = ::operator new(bytes, kAlignment, std::nothrow);
    return {data, data ? bytes : 0};
  }

  // Never allocates and never throws (it runs in ~Workspace): free_ has room for one block more
  // than it keeps, and the blocks beyond the bounds are released on the spot.
  void give(const Workspace::Block& block) noexcept {
    if (block.data == nullptr) return;
#ifdef LOL_ASAN
    ASAN_UNPOISON_MEMORY_REGION(block.data, block.bytes);
#endif
    const std::lock_guard<std::mutex> guard(lock_);
    free_.push_back(block);
    kept_ += block.bytes;
    while (free_.size() > kMaxBlocks || kept_ > kMaxBytes) {
      size_t largest = 0;
      for (size_t k = 1; k < free_.size(); ++k) {
        if (free_[k].bytes > free_[largest].bytes) largest = k;
      }
      kept_ -= free_[largest].bytes;
      ::operator delete(free_[largest].data, kAlignment);
      free_.erase(free_.begin() + static_cast<std::ptrdiff_t>(largest));
    }
  }

 private:
  static constexpr size_t kMaxBlocks = 64;
  static constexpr size_t kMaxBytes = size_t{512} << 20;
  std::mutex lock_;
  std::vector<Workspace::Block> free_;
  size_t kept_ = 0;
};

Pool& pool() {
  static Pool* instance = new Pool;  // never destroyed: usable from other statics' destructors
  return *instance;
}

}  // namespace

Workspace::Workspace(const char* api, int workers, std::initializer_list<int64_t> parts) {
  // In doubles first: a sum or product that overflows int64 is still compared correctly.
  double total = 0.0;
  for (int64_t part : parts)
    total += static_cast<double>(part);
  auto fail_size = [&](double bytes) {
    fail(Status::out_of_memory, api, "could not allocate a workspace of " + show(bytes) + " bytes");
  };
  // A workspace larger than any buffer can be is refused before anything is allocated.
  if (total * 4.0 * workers > static_cast<double>(kMaxBufferBytes))
    fail_size(total * 4.0 * workers);
  int64_t slots = 0;
  for (int64_t part : parts)
    slots += part;
  const size_t bytes = static_cast<size_t>(slots > 0 ? slots : 1) * 4;
  try {
    if (workers > kInline) more_.reserve(static_cast<size_t>(workers - kInline));
  } catch (const std::bad_alloc&) {
    fail_size(static_cast<double>(bytes) * workers);
  }
  for (int w = 0; w < workers; ++w) {
    const Block b = pool().take(bytes);
    if (b.data == nullptr) {
      release();
      fail_size(static_cast<double>(bytes) * workers);
    }
    if (w < kInline) {
      inline_[w] = b;
    } else {
      more_.push_back(b);  // reserved above: cannot throw
    }
    count_ = w + 1;
  }
}

void Workspace::release() noexcept {
  for (int w = 0; w < count_; ++w)
    pool().give(block(w));
  count_ = 0;
  more_.clear();
}

Workspace::~Workspace() {
  release();
}

}  // namespace lol::detail
