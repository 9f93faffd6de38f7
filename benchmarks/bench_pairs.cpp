// The performance goals that compare lol with itself, the machine or OpenCV, timed in pairs
// (docs/performance.md, "Against the targets"):
//   loss/threads   the loss with gradient at (32, 3, 64, 64), r = 4: 1 thread / 2 threads
//   loss/stream    that loss on 1 thread / c = a + b over the same bytes (pred, prev, gradient)
//   dilate/N       one (N, N) plane, 1 thread: r = 32 / r = 1, for N = 64, 256, 1024
//   opencv/N/r     that plane: lol::dilate / cv::dilate, for r = 1, 2, 4, 8, 16, 32, when built
//                  with OpenCV (the two checked equal first, as lol_bench_opencv does)
// Each pair (A, B) is timed in rounds. A round times `calls` calls of A and as many of B, in an
// order drawn at random, so that the machine's drifts (it is shared, and its speed moves from
// minute to minute) fall on both alike. Each side's timed calls follow one untimed call of its
// own, so that each is timed warm, its data in cache, as a Google Benchmark loop times it: the
// streaming bound is the in-cache one, and neither side pays for the other's evictions. Reported:
// the medians of A's and of B's times, and the median of the rounds' ratios A / B. Separate Google
// Benchmark runs of A and B (lol_bench, lol_bench_opencv) are seconds to minutes apart, and their
// ratio carries the drift between them.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <lol/lol.hpp>

#include "bench_data.hpp"
#if LOL_BENCH_OPENCV
#include "opencv_dilate.hpp"
#endif

namespace {

[[noreturn]] void fail(const std::string& message) {
  std::fprintf(stderr, "lol_bench_pairs: %s\n", message.c_str());
  std::exit(1);
}

struct Pair {
  std::string name, a_label, b_label;
  std::function<void()> a, b;
};

struct Result {
  double a_ms = 0, b_ms = 0, ratio = 0;  // medians: per call, and of the rounds' ratios
  int64_t calls = 0;
};

// The seconds that `calls` calls of run take, after one more call, untimed, that warms it.
double seconds_warm(const std::function<void()>& run, int64_t calls) {
  run();
  const auto start = std::chrono::steady_clock::now();
  for (int64_t k = 0; k < calls; ++k)
    run();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

Result measure(const Pair& pair, int rounds, std::mt19937& rng) {
  // Enough calls per round that the quicker side's batch lasts at least 0.5 ms, well above the
  // clock's resolution (the first calls also fill the workspace and thread pools).
  const double quicker = std::min(seconds_warm(pair.a, 1), seconds_warm(pair.b, 1));
  Result result;
  result.calls = std::max<int64_t>(1, static_cast<int64_t>(5e-4 / std::max(quicker, 1e-9)) + 1);
  std::vector<double> a_ms, b_ms, ratios;
  std::bernoulli_distribution a_first(0.5);
  for (int round = 0; round < rounds; ++round) {
    double ta, tb;
    if (a_first(rng)) {
      ta = seconds_warm(pair.a, result.calls);
      tb = seconds_warm(pair.b, result.calls);
    } else {
      tb = seconds_warm(pair.b, result.calls);
      ta = seconds_warm(pair.a, result.calls);
    }
    a_ms.push_back(ta * 1e3 / static_cast<double>(result.calls));
    b_ms.push_back(tb * 1e3 / static_cast<double>(result.calls));
    ratios.push_back(ta / tb);
  }
  result.a_ms = median(a_ms);
  result.b_ms = median(b_ms);
  result.ratio = median(ratios);
  return result;
}

// The loss's inputs and outputs at (32, 3, 64, 64), the suite's frames (lol_bench's BM_Loss).
struct LossCase {
  lol::Shape shape{32, 3, 64, 64, lol::Layout::nchw};
  std::vector<float> prev = lol_bench::sprite_frames(shape, 1, 0);
  std::vector<float> pred = lol_bench::sprite_frames(shape, 1, 2);
  std::vector<float> grad = std::vector<float>(prev.size());
  std::vector<int32_t> radius = std::vector<int32_t>(static_cast<size_t>(shape.batch), 4);

  float run(int32_t threads) {
    lol::Options options;
    options.num_threads = threads;
    const lol::LossInputs in = lol_bench::loss_inputs(pred, prev, radius);
    lol::LossOutputs out;
    out.grad_pred = grad.data();
    return lol::loss(options, shape, in, out);
  }
};

// One thread and two must give the same bits (DESIGN.md); a pair that did not would compare
// different work.
void check_threads_agree(LossCase& loss) {
  const float one = loss.run(1);
  const std::vector<float> grad_one = loss.grad;
  const float two = loss.run(2);
  if (std::memcmp(&one, &two, sizeof(float)) != 0 ||
      std::memcmp(grad_one.data(), loss.grad.data(), grad_one.size() * sizeof(float)) != 0) {
    fail("the loss on 1 and on 2 threads differs");
  }
}

// One (N, N) plane, lol_bench_opencv's timed one, and an output for each side.
struct Plane {
  int64_t n;
  std::vector<float> in, out, peer_out;
  explicit Plane(int64_t size)
      : n(size), in(lol_bench::random_plane(size, 2)), out(in.size()), peer_out(in.size()) {}
  void dilate(int32_t r) { lol_bench::dilate_lol(n, in.data(), r, out.data()); }
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"lol's performance goals that compare lol with itself, the machine or OpenCV"};
  int rounds = 301;
  std::string json_path;
  app.add_option("--rounds", rounds, "rounds per pair (odd, so that the median is one round)")
      ->check(CLI::Range(1, 100000));
  app.add_option("--json", json_path, "also write the results here, as JSON");
  CLI11_PARSE(app, argc, argv);

  LossCase loss;
  check_threads_agree(loss);
  const int64_t count = static_cast<int64_t>(loss.prev.size());
  std::vector<float> sa(loss.prev.size(), 1.0f), sb(sa.size(), 2.0f), sc(sa.size());
  std::vector<Plane> planes;
  for (const int64_t n : {64, 256, 1024})
    planes.emplace_back(n);

  std::vector<Pair> pairs;
  pairs.push_back(
      {"loss/threads", "1 thread", "2 threads", [&] { loss.run(1); }, [&] { loss.run(2); }});
  pairs.push_back({"loss/stream", "loss, 1 thread", "c = a + b", [&] { loss.run(1); },
                   [&] { lol_bench::stream_add(sa.data(), sb.data(), count, sc.data()); }});
  for (Plane& plane : planes) {
    pairs.push_back({"dilate/" + std::to_string(plane.n), "r = 32", "r = 1",
                     [&plane] { plane.dilate(32); }, [&plane] { plane.dilate(1); }});
  }
#if LOL_BENCH_OPENCV
  cv::setNumThreads(1);
  for (Plane& plane : planes) {
    const int side = static_cast<int>(plane.n);
    const cv::Mat src(side, side, CV_32F, plane.in.data());
    for (const int32_t r : {1, 2, 4, 8, 16, 32}) {
      lol_bench::check_dilate(plane.n, r);
      pairs.push_back({"opencv/" + std::to_string(plane.n) + "/" + std::to_string(r), "lol",
                       "cv::dilate", [&plane, r] { plane.dilate(r); },
                       [&plane, src, kernel = lol_bench::square(r)] {
                         cv::Mat dst(src.rows, src.cols, CV_32F, plane.peer_out.data());
                         lol_bench::dilate_opencv(src, kernel, dst);
                       }});
    }
  }
#endif

  std::mt19937 rng(20261220);
  nlohmann::json report = {{"lol_version", lol::version_string()},
                           {"simd_target", lol::simd_target()},
                           {"rounds", rounds},
                           {"pairs", nlohmann::json::array()}};
  std::printf("%-14s %-16s %-12s %12s %12s %10s %7s\n", "pair", "A", "B", "A (ms)", "B (ms)",
              "A / B", "calls");
  for (const Pair& pair : pairs) {
    const Result r = measure(pair, rounds, rng);
    std::printf("%-14s %-16s %-12s %12.4f %12.4f %10.3f %7lld\n", pair.name.c_str(),
                pair.a_label.c_str(), pair.b_label.c_str(), r.a_ms, r.b_ms, r.ratio,
                static_cast<long long>(r.calls));
    report["pairs"].push_back({{"name", pair.name},
                               {"a", pair.a_label},
                               {"b", pair.b_label},
                               {"a_ms", r.a_ms},
                               {"b_ms", r.b_ms},
                               {"ratio", r.ratio},
                               {"calls", r.calls}});
  }
  if (!json_path.empty()) {
    std::ofstream file(json_path);
    file << report.dump(2) << "\n";
    if (!file) fail("could not write " + json_path);
  }
  return 0;
}
