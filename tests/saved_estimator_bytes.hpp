// The mask estimator's saved format (docs/estimators.md), written here independently of
// src/static_mask.cpp, so that tests and the fuzzer can forge and damage buffers: little-endian
// fields at fixed offsets, and a trailing FNV-1a-64 of every byte before it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

namespace lol_saved {

// Byte offsets of the header fields.
constexpr size_t kAtVersion = 8, kAtFlags = 12, kAtHeight = 16, kAtWidth = 24;
constexpr size_t kAtReferenceRadius = 32, kAtReferenceQuantile = 36, kAtRateLo = 40;
constexpr size_t kAtRateHi = 44, kAtMinValue = 48, kAtMinCount = 52, kAtTransitions = 60;
constexpr size_t kAtCounts = 68;

// FNV-1a, 64 bits, as the format specifies.
inline uint64_t Fnv1a(const uint8_t* data, size_t size) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (size_t k = 0; k < size; ++k) {
    h ^= data[k];
    h *= 0x100000001b3ull;
  }
  return h;
}

inline void PutU64(std::vector<uint8_t>& bytes, size_t at, uint64_t v) {
  for (size_t k = 0; k < 8; ++k)
    bytes[at + k] = static_cast<uint8_t>(v >> (8 * k));
}
inline void PutU32(std::vector<uint8_t>& bytes, size_t at, uint32_t v) {
  for (size_t k = 0; k < 4; ++k)
    bytes[at + k] = static_cast<uint8_t>(v >> (8 * k));
}
inline void PutF32(std::vector<uint8_t>& bytes, size_t at, float v) {
  uint32_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  PutU32(bytes, at, bits);
}
inline uint64_t GetU64(const std::vector<uint8_t>& bytes, size_t at) {
  uint64_t v = 0;
  for (size_t k = 0; k < 8; ++k)
    v |= static_cast<uint64_t>(bytes[at + k]) << (8 * k);
  return v;
}

// Replaces the trailing checksum with the right one for the bytes before it (size >= 8).
inline void Reseal(std::vector<uint8_t>& bytes) {
  PutU64(bytes, bytes.size() - 8, Fnv1a(bytes.data(), bytes.size() - 8));
}

}  // namespace lol_saved
