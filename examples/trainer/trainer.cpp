// lol_reference_trainer: a small EDM diffusion world model on a mini-Breakout, trained with the
// locality loss (lambda = 1e-2) and without it (lambda = 0) from the same seeds, then evaluated on
// held-out episodes and reported. lol enters exactly as in a DIAMOND trainer: the estimator
// pipeline gives r_t and M on the training set; each step rebuilds x_hat = c_skip x_noisy + c_out
// F, calls lol::loss, and adds c_out * dL/dx_hat to F's gradient.
#include <lol/lol.hpp>

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <numeric>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "breakout.hpp"
#include "edm.hpp"
#include "images.hpp"
#include "network.hpp"

namespace {

using lol_trainer::Episode;
using lol_trainer::kHistory;
using Clock = std::chrono::steady_clock;

struct Settings {
  std::string out = "report";
  bool quick = false;
  int steps = 3000;
  int seeds = 3;
  std::vector<float> lambdas = {0.0f, 1e-2f};
  int batch = 32;
  int train_episodes = 24, heldout_episodes = 6, episode_length = 200;
  int hidden = 32, layers = 3;
  float lr = 1e-4f;
  int parallel = 2;  // trainings at once (one thread each)
  int eval_transitions = 64, rollouts = 8, horizon = 15;
};

constexpr int kSize = 32;
constexpr int64_t kPlane = kSize * kSize, kFrame = 3 * kPlane;

// A transition usable for training: target frame t of episode e, with kHistory frames before it.
struct Sample {
  int episode, t;
};

struct Data {
  std::vector<Episode> train, heldout;
  lol::LightCones train_cones, heldout_cones;  // M from the training set; r_t of both sets
  std::vector<Sample> train_samples, heldout_samples;
};

std::vector<Sample> samples_of(const std::vector<Episode>& episodes) {
  std::vector<Sample> s;
  for (int e = 0; e < static_cast<int>(episodes.size()); ++e) {
    for (int t = kHistory; t < episodes[static_cast<size_t>(e)].length; ++t)
      s.push_back({e, t});
  }
  return s;
}

std::vector<lol::EpisodeView> views_of(const std::vector<Episode>& episodes) {
  std::vector<lol::EpisodeView> v;
  for (const Episode& e : episodes)
    v.push_back({e.frames.data(), e.length});
  return v;
}

// The inputs of a batch of samples: targets, histories, actions, previous frames, radii.
struct Batch {
  std::vector<float> x, history, prev;
  std::vector<int> actions;
  std::vector<int32_t> radius;
  void fill(const std::vector<Episode>& episodes, const lol::LightCones& cones,
            const std::vector<Sample>& samples, const std::vector<size_t>& picks) {
    const size_t n = picks.size();
    x.resize(n * kFrame);
    prev.resize(n * kFrame);
    history.resize(n * kHistory * kFrame);
    actions.resize(n * kHistory);
    radius.resize(n);
    for (size_t b = 0; b < n; ++b) {
      const Sample& s = samples[picks[b]];
      const Episode& e = episodes[static_cast<size_t>(s.episode)];
      std::copy_n(e.frame(s.t, kSize), kFrame, x.data() + b * kFrame);
      std::copy_n(e.frame(s.t - 1, kSize), kFrame, prev.data() + b * kFrame);
      for (int h = 0; h < kHistory; ++h) {
        std::copy_n(e.frame(s.t - kHistory + h, kSize), kFrame,
                    history.data() + (b * kHistory + h) * kFrame);
        actions[b * kHistory + h] = e.actions[static_cast<size_t>(s.t - kHistory + h)];
      }
      radius[b] = cones.radius[static_cast<size_t>(s.episode)][static_cast<size_t>(s.t - 1)];
    }
  }
};

// Noise of one batch: sigma per sample, x_noisy = x + sigma eps + sigma_offset eps_channel.
void add_noise(const lol_trainer::EdmConfig& edm, std::mt19937& rng, const std::vector<float>& x,
               size_t batch, std::vector<float>& sigma, std::vector<float>& x_noisy) {
  std::normal_distribution<float> normal(0.0f, 1.0f);
  sigma.resize(batch);
  x_noisy.resize(x.size());
  for (size_t b = 0; b < batch; ++b) {
    sigma[b] = lol_trainer::sample_sigma(edm, rng);
    for (int c = 0; c < 3; ++c) {
      const float offset = edm.sigma_offset * normal(rng);
      for (int64_t p = 0; p < kPlane; ++p) {
        const size_t k = b * kFrame + static_cast<size_t>(c * kPlane + p);
        x_noisy[k] = x[k] + sigma[b] * normal(rng) + offset;
      }
    }
  }
}

// The EDM objective on a batch: mean (F - (x - c_skip x_noisy) / c_out)^2 and, if grad_f is given,
// its gradient with respect to F.
double edm_loss(const lol_trainer::Denoiser& d, const std::vector<float>& f,
                const std::vector<float>& x, const std::vector<float>& x_noisy, size_t batch,
                std::vector<float>* grad_f) {
  double total = 0.0;
  const double count = static_cast<double>(batch * kFrame);
  if (grad_f) grad_f->resize(f.size());
  for (size_t b = 0; b < batch; ++b) {
    const auto& p = d.preconditioners()[b];
    for (int64_t k = 0; k < kFrame; ++k) {
      const size_t i = b * kFrame + static_cast<size_t>(k);
      const float target = (x[i] - p.c_skip * x_noisy[i]) / p.c_out;
      const float diff = f[i] - target;
      total += static_cast<double>(diff) * diff;
      if (grad_f) (*grad_f)[i] = static_cast<float>(2.0 * diff / count);
    }
  }
  return total / count;
}

struct Progress {
  std::atomic<int64_t> done{0};
  int64_t total = 1;
  Clock::time_point start = Clock::now();
  bool terminal = isatty(STDERR_FILENO) != 0;
  std::mutex lock;
  int last_logged = -1;

  void report(const char* what) {
    const int64_t d = done.load();
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    const double eta =
        d > 0 ? elapsed * static_cast<double>(total - d) / static_cast<double>(d) : 0;
    const int percent = static_cast<int>(100 * d / total);
    const std::lock_guard<std::mutex> guard(lock);
    if (terminal) {
      const int width = 30, filled = width * percent / 100;
      std::fprintf(stderr, "\r[%s%s] %3d%%  %lld/%lld steps  %s  ETA %dm%02ds   ",
                   std::string(static_cast<size_t>(filled), '#').c_str(),
                   std::string(static_cast<size_t>(width - filled), '.').c_str(), percent,
                   static_cast<long long>(d), static_cast<long long>(total), what,
                   static_cast<int>(eta) / 60, static_cast<int>(eta) % 60);
      std::fflush(stderr);
    } else if (percent / 10 != last_logged / 10 || d == total) {
      last_logged = percent;
      std::fprintf(stderr, "progress: %d%% (%lld/%lld steps, %.0f s elapsed, ETA %.0f s) %s\n",
                   percent, static_cast<long long>(d), static_cast<long long>(total), elapsed, eta,
                   what);
    }
  }
  void finish() {
    if (terminal) std::fprintf(stderr, "\n");
  }
};

struct RunResult {
  float lambda = 0.0f;
  uint32_t seed = 0;
  double edm_loss = 0.0, one_step_acausal_mass = 0.0, lol_time_fraction = 0.0;
  double train_seconds = 0.0, final_train_edm_loss = 0.0;
  std::vector<double> rollout_hausdorff;
  lol_trainer::Image figure;  // consecutive predicted frames with their violations
};

// Boundaries of `next` outside Dilate_r of `prev`'s (red) and of `prev` with no successor within
// r in `next` (blue), in any channel: the paper's Figure 1 overlay.
void violations(const float* prev, const float* next, int32_t r,
                std::vector<unsigned char>& emerged, std::vector<unsigned char>& vanished) {
  const lol::Shape one{1, 3, kSize, kSize, lol::Layout::nchw};
  std::vector<float> ep(kFrame), en(kFrame), sp(kFrame), sn(kFrame), dp(kFrame), dn(kFrame);
  lol::Options o;
  o.num_threads = 1;
  lol::edges(o, one, prev, ep.data());
  lol::edges(o, one, next, en.data());
  for (int64_t k = 0; k < kFrame; ++k) {
    sp[k] = ep[k] > 0.0f ? 1.0f : 0.0f;
    sn[k] = en[k] > 0.0f ? 1.0f : 0.0f;
  }
  lol::dilate(one, sp.data(), r, dp.data(), 1);
  lol::dilate(one, sn.data(), r, dn.data(), 1);
  emerged.assign(kPlane, 0);
  vanished.assign(kPlane, 0);
  for (int c = 0; c < 3; ++c) {
    for (int64_t p = 0; p < kPlane; ++p) {
      const int64_t k = c * kPlane + p;
      if (sn[k] > 0.0f && dp[k] == 0.0f) emerged[p] = 1;
      if (sp[k] > 0.0f && dn[k] == 0.0f) vanished[p] = 1;
    }
  }
}

RunResult train_and_evaluate(const Settings& st, const Data& data, float lambda, uint32_t seed,
                             Progress& progress) {
  RunResult result;
  result.lambda = lambda;
  result.seed = seed;
  const lol_trainer::EdmConfig edm;
  lol_trainer::Denoiser denoiser(edm, kSize, st.hidden, st.layers, seed);
  lol_trainer::AdamW optimizer(denoiser.network().parameters().size(), st.lr, 1e-2f);
  std::mt19937 rng(seed * 7919u + 17u);  // the same stream for every lambda: same data order
  std::uniform_int_distribution<size_t> pick(0, data.train_samples.size() - 1);
  const size_t batch = static_cast<size_t>(st.batch);

  lol::Options lol_options;
  lol_options.lambda = lambda;
  lol_options.num_threads = 1;  // two trainings run at once, one core each
  const lol::Shape shape{static_cast<int64_t>(batch), 3, kSize, kSize, lol::Layout::nchw};
  Batch b;
  std::vector<size_t> picks(batch);
  std::vector<float> sigma, x_noisy, f(batch * kFrame), x_hat(batch * kFrame), grad_f,
      grad_x_hat(batch * kFrame);
  double lol_seconds = 0.0, step_seconds = 0.0, recent_loss = 0.0;
  int recent = 0;
  const auto train_start = Clock::now();
  for (int step = 0; step < st.steps; ++step) {
    const auto step_start = Clock::now();
    for (size_t& p : picks)
      p = pick(rng);
    b.fill(data.train, data.train_cones, data.train_samples, picks);
    add_noise(edm, rng, b.x, batch, sigma, x_noisy);
    denoiser.forward(x_noisy.data(), sigma.data(), b.history.data(), b.actions.data(),
                     static_cast<int>(batch), f.data(), x_hat.data());
    const double loss = edm_loss(denoiser, f, b.x, x_noisy, batch, &grad_f);
    if (lambda > 0.0f) {
      const auto lol_start = Clock::now();
      lol::LossInputs in;
      in.pred = x_hat.data();
      in.prev = b.prev.data();
      in.mask = data.train_cones.mask.data();
      in.radius = b.radius.data();
      in.sigma = sigma.data();
      lol::LossOutputs out;
      out.grad_pred = grad_x_hat.data();
      lol::loss(lol_options, shape, in, out);
      // x_hat = c_skip x_noisy + c_out F: dL/dF = c_out dL/dx_hat.
      for (size_t s = 0; s < batch; ++s) {
        const float c_out = denoiser.preconditioners()[s].c_out;
        for (int64_t k = 0; k < kFrame; ++k) {
          grad_f[s * kFrame + static_cast<size_t>(k)] += c_out * grad_x_hat[s * kFrame + k];
        }
      }
      lol_seconds += std::chrono::duration<double>(Clock::now() - lol_start).count();
    }
    denoiser.backward(grad_f.data());
    lol_trainer::clip_grad_norm(denoiser.network().gradients(), 1.0f);
    optimizer.step(denoiser.network().parameters(), denoiser.network().gradients());
    denoiser.network().zero_grad();
    step_seconds += std::chrono::duration<double>(Clock::now() - step_start).count();
    if (step >= st.steps - std::max(1, st.steps / 10)) {
      recent_loss += loss;
      ++recent;
    }
    ++progress.done;
    if (step % 10 == 0) progress.report("training");
  }
  result.train_seconds = std::chrono::duration<double>(Clock::now() - train_start).count();
  result.lol_time_fraction = lambda > 0.0f ? lol_seconds / step_seconds : 0.0;
  result.final_train_edm_loss = recent_loss / std::max(1, recent);

  // (c) Held-out EDM loss, on the same noised batches for every run.
  {
    std::mt19937 eval_rng(12345);
    std::uniform_int_distribution<size_t> eval_pick(0, data.heldout_samples.size() - 1);
    double total = 0.0;
    const int batches = 8;
    for (int k = 0; k < batches; ++k) {
      for (size_t& p : picks)
        p = eval_pick(eval_rng);
      b.fill(data.heldout, data.heldout_cones, data.heldout_samples, picks);
      add_noise(edm, eval_rng, b.x, batch, sigma, x_noisy);
      denoiser.forward(x_noisy.data(), sigma.data(), b.history.data(), b.actions.data(),
                       static_cast<int>(batch), f.data(), nullptr);
      total += edm_loss(denoiser, f, b.x, x_noisy, batch, nullptr);
    }
    result.edm_loss = total / batches;
  }

  const lol_trainer::SamplerConfig sampler;
  // (a) One-step acausal mass: sampled predictions from the true history; emerge + vanish at the
  // true r_t in the support form (small kappa), sum over the frame, with the training mask.
  {
    std::mt19937 eval_rng(777);
    std::uniform_int_distribution<size_t> eval_pick(0, data.heldout_samples.size() - 1);
    const size_t n = static_cast<size_t>(st.eval_transitions);
    std::vector<size_t> eval_picks(n);
    for (size_t& p : eval_picks)
      p = eval_pick(eval_rng);
    b.fill(data.heldout, data.heldout_cones, data.heldout_samples, eval_picks);
    std::vector<float> predicted(n * kFrame), emerge(n), vanish(n);
    std::mt19937 noise_rng(seed + 99u);
    for (size_t start = 0; start < n; start += batch) {
      const size_t m = std::min(batch, n - start);
      denoiser.sample(sampler, b.history.data() + start * kHistory * kFrame,
                      b.actions.data() + start * kHistory, static_cast<int>(m), noise_rng,
                      predicted.data() + start * kFrame);
    }
    lol::Options support;
    support.cone_sharpness = 1e-3f;
    support.reduction = lol::Reduction::sum;
    support.lambda = 1.0f;
    support.num_threads = 1;
    support.check_finite = false;  // a diverged model's NaN would be reported, not rejected
    lol::LossInputs in;
    in.pred = predicted.data();
    in.prev = b.prev.data();
    in.mask = data.train_cones.mask.data();
    in.radius = b.radius.data();
    lol::LossOutputs out;
    out.emerge = emerge.data();
    out.vanish = vanish.data();
    lol::loss(support, {static_cast<int64_t>(n), 3, kSize, kSize, lol::Layout::nchw}, in, out);
    double mass = 0.0;
    for (size_t s = 0; s < n; ++s)
      mass += static_cast<double>(emerge[s]) + vanish[s];
    result.one_step_acausal_mass = mass / static_cast<double>(n);
  }

  // (b) Autoregressive rollouts driven by the recorded actions; Hausdorff distance between the
  // predicted and true boundary sets (chessboard, per channel, max over channels) per horizon.
  {
    const int r_count = st.rollouts, horizon = st.horizon;
    std::vector<Sample> starts;
    for (int k = 0; k < r_count; ++k) {
      const int e = k % static_cast<int>(data.heldout.size());
      const int length = data.heldout[static_cast<size_t>(e)].length;
      const int t0 = kHistory + (k / static_cast<int>(data.heldout.size()) * 37 + 11) %
                                    std::max(1, length - kHistory - horizon);
      starts.push_back({e, t0});
    }
    const size_t n = starts.size();
    std::vector<float> history(n * kHistory * kFrame), next(n * kFrame), truth(n * kFrame);
    std::vector<float> first_pred(n * kFrame);
    std::vector<int> actions(n * kHistory);
    for (size_t s = 0; s < n; ++s) {
      const Episode& e = data.heldout[static_cast<size_t>(starts[s].episode)];
      for (int h = 0; h < kHistory; ++h) {
        std::copy_n(e.frame(starts[s].t - kHistory + h, kSize), kFrame,
                    history.data() + (s * kHistory + h) * kFrame);
      }
    }
    std::mt19937 noise_rng(seed + 555u);
    lol::RadiusOptions hausdorff;
    hausdorff.symmetric = true;
    lol::Options edges_options;
    edges_options.num_threads = 1;
    edges_options.check_finite = false;
    std::vector<int32_t> distance(n);
    const int32_t figure_radius = std::max(1, data.train_cones.dataset_radius);
    std::vector<lol_trainer::Image> pairs;
    for (int h = 0; h < horizon; ++h) {
      for (size_t s = 0; s < n; ++s) {
        const Episode& e = data.heldout[static_cast<size_t>(starts[s].episode)];
        const int t = starts[s].t + h;  // the frame being predicted
        for (int k = 0; k < kHistory; ++k) {
          actions[s * kHistory + static_cast<size_t>(k)] =
              e.actions[static_cast<size_t>(t - kHistory + k)];
        }
        std::copy_n(e.frame(t, kSize), kFrame, truth.data() + s * kFrame);
      }
      denoiser.sample(sampler, history.data(), actions.data(), static_cast<int>(n), noise_rng,
                      next.data());
      lol::light_cone_radius(edges_options, hausdorff,
                             {static_cast<int64_t>(n), 3, kSize, kSize, lol::Layout::nchw},
                             next.data(), truth.data(), nullptr, distance.data());
      double mean = 0.0;
      for (int32_t d : distance)
        mean += d;
      result.rollout_hausdorff.push_back(mean / static_cast<double>(n));
      // Figure 1: consecutive predicted frames of the first rollout, a few horizons apart.
      if (h >= 1 && h % 3 == 1 && pairs.size() < 4) {
        std::vector<unsigned char> emerged, vanished;
        const float* before = history.data() + (kHistory - 1) * kFrame;
        violations(before, next.data(), figure_radius, emerged, vanished);
        pairs.push_back(
            lol_trainer::violation_pair(before, next.data(), kSize, emerged, vanished, 6));
      }
      // Slide the window: drop the oldest frame, append the prediction.
      for (size_t s = 0; s < n; ++s) {
        float* hist = history.data() + s * kHistory * kFrame;
        std::copy(hist + kFrame, hist + kHistory * kFrame, hist);
        std::copy_n(next.data() + s * kFrame, kFrame, hist + (kHistory - 1) * kFrame);
      }
    }
    result.figure = lol_trainer::stack(pairs, 8);
  }
  return result;
}

std::string fixed(double v, int digits = 3) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << v;
  return s.str();
}

struct Stats {
  double mean = 0.0, stdev = 0.0;
};
Stats stats(const std::vector<double>& v) {
  Stats s;
  if (v.empty()) return s;
  for (double x : v)
    s.mean += x;
  s.mean /= static_cast<double>(v.size());
  for (double x : v)
    s.stdev += (x - s.mean) * (x - s.mean);
  s.stdev = v.size() > 1 ? std::sqrt(s.stdev / static_cast<double>(v.size() - 1)) : 0.0;
  return s;
}

std::string lambda_name(float lambda) {
  std::ostringstream s;
  s << lambda;
  return s.str();
}

}  // namespace

int main(int argc, char** argv) {
  Settings st;
  CLI::App app{
      "lol's reference trainer: an EDM world model on a mini-Breakout, with and without "
      "the locality loss"};
  app.add_option("--out", st.out, "report folder")->capture_default_str();
  app.add_flag("--quick", st.quick, "one seed, a few hundred steps, under a minute (tests)");
  app.add_option("--steps", st.steps, "training steps per run")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--seeds", st.seeds, "seeds per lambda")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--lambdas", st.lambdas, "lambda values")->capture_default_str();
  app.add_option("--batch", st.batch, "batch size")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--lr", st.lr, "AdamW learning rate")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--parallel", st.parallel, "trainings run at once")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--train-episodes", st.train_episodes, "training episodes")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  if (st.quick) {
    st.seeds = 1;
    if (app.count("--steps") == 0) st.steps = 150;
    st.train_episodes = 8;
    st.heldout_episodes = 2;
    st.episode_length = 120;
    st.eval_transitions = 32;
    st.rollouts = 4;
  }
  for (float l : st.lambdas) {
    if (!(l >= 0.0f) || !std::isfinite(l)) {
      std::fprintf(stderr, "--lambdas: %g is not a finite value >= 0\n", static_cast<double>(l));
      return 2;
    }
  }
  const auto start = Clock::now();
  std::filesystem::create_directories(st.out);

  // Data: training and held-out episodes, then the estimator pipeline as a trainer runs it.
  Data data;
  const lol_trainer::BreakoutConfig game;
  data.train = lol_trainer::generate_episodes(game, st.train_episodes, st.episode_length, 1);
  data.heldout = lol_trainer::generate_episodes(game, st.heldout_episodes, st.episode_length, 2);
  data.train_samples = samples_of(data.train);
  data.heldout_samples = samples_of(data.heldout);
  data.train_cones =
      lol::estimate_light_cones({}, 3, kSize, kSize, lol::Layout::nchw, views_of(data.train));
  // Held-out r_t use the training set's mask, as a trainer would.
  for (const Episode& ep : data.heldout) {
    std::vector<int32_t> radius(static_cast<size_t>(ep.length - 1));
    lol::light_cone_radius({}, {}, {ep.length - 1, 3, kSize, kSize, lol::Layout::nchw},
                           ep.frames.data(), ep.frames.data() + kFrame,
                           data.train_cones.mask.data(), radius.data());
    data.heldout_cones.radius.push_back(std::move(radius));
  }
  double masked = 0.0;
  for (float m : data.train_cones.mask)
    masked += m < 0.5f;
  std::fprintf(stderr,
               "data: %d training and %d held-out episodes of %d frames (3, %d, %d); r_ref = %d, "
               "dataset radius = %d, %.0f pixels with M < 0.5\n",
               st.train_episodes, st.heldout_episodes, st.episode_length, kSize, kSize,
               data.train_cones.reference_radius, data.train_cones.dataset_radius, masked);

  // Every (lambda, seed), `parallel` at a time.
  struct Job {
    float lambda;
    uint32_t seed;
  };
  std::vector<Job> jobs;
  for (int s = 0; s < st.seeds; ++s) {
    for (float l : st.lambdas)
      jobs.push_back({l, static_cast<uint32_t>(s + 1)});
  }
  Progress progress;
  progress.total = static_cast<int64_t>(jobs.size()) * st.steps;
  std::vector<RunResult> results(jobs.size());
  std::atomic<size_t> next_job{0};
  auto worker = [&] {
    for (size_t j = next_job++; j < jobs.size(); j = next_job++) {
      results[j] = train_and_evaluate(st, data, jobs[j].lambda, jobs[j].seed, progress);
    }
  };
  std::vector<std::thread> threads;
  for (int t = 1; t < std::min<int>(st.parallel, static_cast<int>(jobs.size())); ++t) {
    threads.emplace_back(worker);
  }
  worker();
  for (auto& t : threads)
    t.join();
  progress.report("done");
  progress.finish();

  // summary.json
  nlohmann::json summary;
  summary["setup"] = {
      {"steps", st.steps},
      {"batch", st.batch},
      {"lr", st.lr},
      {"seeds", st.seeds},
      {"lambdas", st.lambdas},
      {"frame", {3, kSize, kSize}},
      {"train_episodes", st.train_episodes},
      {"heldout_episodes", st.heldout_episodes},
      {"episode_length", st.episode_length},
      {"network_parameters",
       lol_trainer::Denoiser({}, kSize, st.hidden, st.layers, 1).network().parameters().size()},
      {"reference_radius", data.train_cones.reference_radius},
      {"dataset_radius", data.train_cones.dataset_radius},
      {"simd_target", lol::simd_target()}};
  for (const RunResult& r : results) {
    summary["runs"].push_back({{"lambda", r.lambda},
                               {"seed", r.seed},
                               {"one_step_acausal_mass", r.one_step_acausal_mass},
                               {"rollout_hausdorff", r.rollout_hausdorff},
                               {"edm_loss", r.edm_loss},
                               {"final_train_edm_loss", r.final_train_edm_loss},
                               {"lol_time_fraction", r.lol_time_fraction},
                               {"train_seconds", r.train_seconds}});
  }
  {
    std::ofstream file(std::filesystem::path(st.out) / "summary.json");
    file << summary.dump(2) << "\n";
  }

  // Per lambda: statistics over seeds, the Hausdorff plot, one Figure 1 image.
  std::map<float, std::vector<const RunResult*>> by_lambda;
  for (const RunResult& r : results)
    by_lambda[r.lambda].push_back(&r);
  std::vector<lol_trainer::Series> series;
  for (const auto& entry : by_lambda) {
    const float lambda = entry.first;
    const auto& runs = entry.second;  // not a structured binding: lambdas capture it (clang 14)
    lol_trainer::Series s;
    s.label = "lambda = " + lambda_name(lambda);
    for (int h = 0; h < st.horizon; ++h) {
      std::vector<double> v;
      for (const RunResult* r : runs)
        v.push_back(r->rollout_hausdorff[static_cast<size_t>(h)]);
      const Stats hs = stats(v);
      s.mean.push_back(hs.mean);
      s.spread.push_back(hs.stdev);
    }
    series.push_back(s);
    lol_trainer::write_png(
        (std::filesystem::path(st.out) / ("figure1_lambda_" + lambda_name(lambda) + ".png"))
            .string(),
        runs.front()->figure);
  }
  lol_trainer::write_hausdorff_plot((std::filesystem::path(st.out) / "hausdorff.png").string(),
                                    series, "Rollout boundary Hausdorff distance (held-out)");

  // report.md
  std::ostringstream md;
  md << "# lol reference trainer: does the locality loss help here?\n\n";
  md << "## Setup\n\n";
  md << "- Game: mini-Breakout, (3, 32, 32) frames in [-1, 1]; " << st.train_episodes
     << " training and " << st.heldout_episodes << " held-out episodes of " << st.episode_length
     << " frames, a noisy ball-following policy. The ball's direction after a bounce is drawn "
        "from a few options, so the next frame is multimodal; a HUD score changes when a brick "
        "breaks.\n";
  md << "- Estimators (lol::estimate_light_cones on the training set): r_ref = "
     << data.train_cones.reference_radius
     << ", dataset radius = " << data.train_cones.dataset_radius << ", " << masked << " of "
     << kPlane
     << " pixels with M < 0.5. Every transition's r_t is used as its light-cone radius.\n";
  md << "- Denoiser: EDM preconditioning as DIAMOND (sigma_data 0.5, offset noise 0.3, "
        "log-normal training sigma N(-0.4, 1.2^2) clipped to [2e-3, 20]); F a "
     << st.layers << "-layer 3x3 convolutional network with " << st.hidden << " channels ("
     << summary["setup"]["network_parameters"]
     << " parameters) on c_in x_noisy and the 4 "
        "previous frames / sigma_data, conditioned on Fourier features of c_noise and the 4 "
        "previous actions; AdamW (lr "
     << st.lr << ", weight decay 1e-2), gradient-norm clip 1, batch " << st.batch << ", "
     << st.steps << " steps per run.\n";
  md << "- LoL: x_hat = c_skip x_noisy + c_out F; L = lol::loss(x_hat, previous frame, M, r_t, "
        "sigma) with DESIGN.md's defaults (kappa = 1, t = 0.05, sigma_gate = 1, mean); c_out "
        "dL/dx_hat added to F's gradient. lambda in {";
  for (size_t k = 0; k < st.lambdas.size(); ++k)
    md << (k ? ", " : "") << st.lambdas[k];
  md << "}, seeds 1.." << st.seeds << ", everything else identical.\n";
  md << "- Sampling: Euler, NFE = 3, sigma_max = 5, sigma_min = 2e-3, rho = 7, from std-1 "
        "noise.\n";
  md << "- Evaluation (held-out): (a) one-step acausal mass = emerge + vanish (sum over the frame, "
        "support form kappa = 1e-3, training mask) of a sampled prediction from the true history "
        "at the true r_t, mean over "
     << st.eval_transitions << " transitions; (b) " << st.rollouts << " autoregressive rollouts of "
     << st.horizon
     << " steps driven by the recorded actions: chessboard Hausdorff distance between predicted "
        "and true boundary sets (per channel, max over channels; 32 when one side is empty); (c) "
        "EDM loss on 8 fixed noised batches; (d) the lol::loss call's share of the training "
        "step's wall time.\n\n";
  md << "## Results (mean +- std over seeds)\n\n";
  md << "| lambda | one-step acausal mass | Hausdorff h=1 | h=5 | h=10 | h=15 | mean h=1..15 | "
        "held-out EDM loss | LoL share of step |\n|---|---|---|---|---|---|---|---|---|\n";
  std::map<float, std::map<std::string, Stats>> table;
  for (const auto& entry : by_lambda) {
    const float lambda = entry.first;
    const auto& runs = entry.second;  // not a structured binding: lambdas capture it (clang 14)
    auto column = [&](auto get) {
      std::vector<double> v;
      for (const RunResult* r : runs)
        v.push_back(get(*r));
      return stats(v);
    };
    auto& row = table[lambda];
    row["mass"] = column([](const RunResult& r) { return r.one_step_acausal_mass; });
    row["edm"] = column([](const RunResult& r) { return r.edm_loss; });
    row["share"] = column([](const RunResult& r) { return r.lol_time_fraction; });
    row["h_mean"] = column([](const RunResult& r) {
      return std::accumulate(r.rollout_hausdorff.begin(), r.rollout_hausdorff.end(), 0.0) /
             static_cast<double>(r.rollout_hausdorff.size());
    });
    md << "| " << lambda << " | " << fixed(row["mass"].mean) << " +- " << fixed(row["mass"].stdev);
    for (int h : {1, 5, 10, 15}) {
      const Stats hs = column([h](const RunResult& r) {
        return r.rollout_hausdorff[static_cast<size_t>(
            std::min<int>(h, static_cast<int>(r.rollout_hausdorff.size())) - 1)];
      });
      md << " | " << fixed(hs.mean, 2) << " +- " << fixed(hs.stdev, 2);
    }
    md << " | " << fixed(row["h_mean"].mean, 2) << " +- " << fixed(row["h_mean"].stdev, 2) << " | "
       << fixed(row["edm"].mean, 4) << " +- " << fixed(row["edm"].stdev, 4) << " | "
       << (lambda > 0.0f ? fixed(100.0 * row["share"].mean, 2) + " %" : std::string("-")) << " |\n";
  }
  md << "\nPer-run numbers are in `summary.json`; `hausdorff.png` plots the Hausdorff distance "
        "against the horizon; `figure1_lambda_*.png` show consecutive predicted frames of a "
        "rollout (first seed) with red where boundaries emerged outside the light cone of the "
        "previous predicted frame (r = dataset radius) and blue where boundaries vanished without "
        "a successor.\n\n";
  md << "## Reading\n\n";
  if (by_lambda.size() >= 2) {
    const float base = by_lambda.begin()->first, with = by_lambda.rbegin()->first;
    auto compare = [&](const char* key, const char* what, bool lower_is_better) {
      const Stats a = table[base][key], c = table[with][key];
      const double diff = c.mean - a.mean;
      const double noise = std::max(a.stdev, c.stdev);
      const bool better = lower_is_better ? diff < 0 : diff > 0;
      md << "- " << what << ": " << fixed(a.mean, 4) << " at lambda = " << base << " vs "
         << fixed(c.mean, 4) << " at lambda = " << with << " (" << (diff >= 0 ? "+" : "")
         << fixed(100.0 * diff / std::max(1e-12, std::fabs(a.mean)), 1) << " %). ";
      if (st.seeds < 2) {
        md << "With one seed there is no spread to judge it by.\n";
      } else if (std::fabs(diff) <= noise) {
        md << "The difference is within the spread over seeds (" << fixed(noise, 4)
           << "): no measurable effect.\n";
      } else {
        md << "The difference is larger than the spread over seeds (" << fixed(noise, 4)
           << "): " << (better ? "LoL helps" : "LoL hurts") << " here.\n";
      }
    };
    compare("mass", "One-step acausal mass", true);
    compare("h_mean", "Mean rollout Hausdorff distance", true);
    compare("edm", "Held-out EDM loss", true);
    md << "- Cost: the lol::loss call (value and gradient, one thread) takes "
       << fixed(100.0 * table[with]["share"].mean, 2)
       << " % of a training step's wall time here (a tiny network on 32x32 frames; next to a real "
          "DIAMOND U-Net the share is far smaller).\n";
    md << "- At lambda = 1e-2 with the mean reduction, L is of order 1e-4 next to an EDM loss of "
          "order 0.1, so its pull on F is small; these runs are short and the network is small. "
          "Read the numbers above as what they are, not as a confirmation or refutation of the "
          "paper's Atari results.\n";
  }
  md << "\nGenerated by `lol_reference_trainer` in "
     << fixed(std::chrono::duration<double>(Clock::now() - start).count(), 0) << " s on "
     << std::thread::hardware_concurrency() << " cores (SIMD target " << lol::simd_target()
     << ").\n";
  {
    std::ofstream file(std::filesystem::path(st.out) / "report.md");
    file << md.str();
  }
  std::printf("%s", md.str().c_str());
  std::fprintf(stderr, "wrote %s/report.md, summary.json, hausdorff.png, figure1_lambda_*.png\n",
               st.out.c_str());
  return 0;
}
