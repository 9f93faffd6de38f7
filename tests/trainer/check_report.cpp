// Checks that a report folder written by lol_reference_trainer is well formed: report.md with its
// sections, summary.json with every run's required fields (finite numbers, 15 horizons), and the
// PNG files. Exit status 0 when it is; otherwise it prints what is wrong.
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

int failures = 0;

void expect(bool ok, const std::string& what) {
  if (!ok) {
    std::fprintf(stderr, "report check failed: %s\n", what.c_str());
    ++failures;
  }
}

bool is_png(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  char signature[8] = {};
  file.read(signature, 8);
  const unsigned char expected[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  return file.gcount() == 8 &&
         std::equal(signature, signature + 8, expected,
                    [](char a, unsigned char b) { return static_cast<unsigned char>(a) == b; }) &&
         std::filesystem::file_size(path) > 100;
}

bool finite_number(const nlohmann::json& v) {
  return v.is_number() && std::isfinite(v.get<double>());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s REPORT_DIR EXPECTED_RUNS\n", argv[0]);
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  const int expected_runs = std::atoi(argv[2]);
  std::ifstream md_file(dir / "report.md");
  std::stringstream md;
  md << md_file.rdbuf();
  for (const char* section : {"# lol reference trainer", "## Setup", "## Results", "## Reading"}) {
    expect(md.str().find(section) != std::string::npos,
           std::string("report.md has no '") + section + "'");
  }
  std::ifstream json_file(dir / "summary.json");
  nlohmann::json summary;
  try {
    json_file >> summary;
  } catch (const std::exception& e) {
    expect(false, std::string("summary.json does not parse: ") + e.what());
    return 1;
  }
  expect(summary.contains("runs") && summary["runs"].is_array(), "summary.json has no runs array");
  if (failures) return 1;
  expect(static_cast<int>(summary["runs"].size()) == expected_runs,
         "summary.json has " + std::to_string(summary["runs"].size()) + " runs, expected " +
             std::to_string(expected_runs));
  for (const auto& run : summary["runs"]) {
    for (const char* key : {"lambda", "seed", "one_step_acausal_mass", "edm_loss"}) {
      expect(run.contains(key) && finite_number(run[key]), std::string("a run's ") + key);
    }
    expect(run.contains("rollout_hausdorff") && run["rollout_hausdorff"].is_array() &&
               run["rollout_hausdorff"].size() == 15,
           "a run's rollout_hausdorff is not 15 numbers");
    if (run.contains("rollout_hausdorff")) {
      for (const auto& v : run["rollout_hausdorff"]) {
        expect(finite_number(v) && v.get<double>() >= 0.0, "a Hausdorff distance");
      }
    }
  }
  expect(is_png(dir / "hausdorff.png"), "hausdorff.png is not a PNG");
  int figures = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("figure1_lambda_", 0) == 0) {
      expect(is_png(entry.path()), name + " is not a PNG");
      ++figures;
    }
  }
  expect(figures >= 2, "fewer than two figure1_lambda_*.png");
  if (failures == 0) std::printf("report in %s is well formed\n", dir.string().c_str());
  return failures == 0 ? 0 : 1;
}
