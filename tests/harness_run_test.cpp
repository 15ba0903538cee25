// drc run end to end on a tiny config, and the config validator's refusals.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "harness/experiment/config.hpp"
#include "harness/experiment/runner.hpp"
#include "harness/scenes/scene.hpp"

namespace drc {
namespace {

using nlohmann::json;

std::string temp_dir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("drc_test_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

json read_json(const std::string& path) {
  std::ifstream in(path);
  return json::parse(in);
}

std::string cfg_output(const json& j) {
  return j["output"].get<std::string>();
}

void expect_config_error_text(const std::string& text, const std::string& path) {
  try {
    parse_config(json::parse(text));
    ADD_FAILURE() << "accepted: " << text;
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), path) << e.what();
  }
}

TEST(HarnessRun, TinyConfigEndToEnd) {
  const std::string dir = temp_dir("tiny");
  json j = json::parse(R"({
    "experiment": "tiny",
    "setup": {"scenes": ["c60"], "seed": 3},
    "sweep": {"kernels": ["fr_ray"], "dims": 16, "views": [[1, 2, 3], [-5, 1, 2]],
              "early_termination": [true, false]},
    "timing": {"repetitions": 2}
  })");
  j["output"] = dir + "/tiny.json";
  j["images"] = dir + "/img";
  const Config cfg = parse_config(j);
  ASSERT_EQ(cfg.cases.size(), 4u);
  RunOptions opt;
  opt.quiet = true;
  opt.command_line = "test";
  const RunSummary s = run_experiment(cfg, opt);
  EXPECT_EQ(s.ran, 4u);
  EXPECT_EQ(s.verify_failures, 0u);

  const json r = read_json(cfg.output);
  EXPECT_EQ(r["schema_version"], kResultsSchemaVersion);
  ASSERT_EQ(r["contexts"].size(), 1u);  // one run: every record measured in one context
  EXPECT_FALSE(r.contains("context"));
  for (const char* key : {"git_commit", "git_dirty", "compiler", "build_type", "cpu", "cores",
                          "tbb_version", "host", "date", "command_line", "benchmark"}) {
    EXPECT_TRUE(r["contexts"][0].contains(key)) << key;
  }
  ASSERT_EQ(r["cases"].size(), 4u);
  // Counters in the file equal what the kernel reports for the same frame, computed here.
  const Volume volume = voxelize(make_scene("c60", {16, 16, 16}, 3), {16, 16, 16});
  for (const json& rec : r["cases"]) {
    const IVec3 dir3 = rec["view"]["direction"].get<IVec3>();
    RenderParams params;
    params.early_termination = rec["early_termination"].get<bool>();
    const View view(volume.dims(), dir3);
    const Screen screen = make_screen(view);
    const Frame f = render_frame(find_kernel("fr_ray"), {volume, view, screen, params}, {});
    EXPECT_EQ(rec["visits"]["tested"].get<std::uint64_t>(), f.counters.voxels_tested);
    EXPECT_EQ(rec["visits"]["proven_empty"].get<std::uint64_t>(), 0u);  // fr_ray skips nothing
    EXPECT_EQ(rec["visits"]["decided"].get<std::uint64_t>(), f.counters.voxels_tested);
    EXPECT_EQ(rec["rays"]["hit"].get<std::uint64_t>(), f.counters.rays_hit);
    EXPECT_EQ(rec["rays"]["crossing"].get<std::uint64_t>(), f.counters.rays_crossing);
    EXPECT_EQ(rec["rays"]["rectangle"].get<std::uint64_t>(), f.counters.rays_rectangle);
    EXPECT_EQ(rec["time"]["all_s"].size(), 2u);
    EXPECT_EQ(rec["context"], 0);
    EXPECT_EQ(rec["case"]["timing"]["repetitions"], 2);
    EXPECT_EQ(rec["noise"]["load_before"].size(), 3u);
    EXPECT_TRUE(rec.contains("noisy"));
    EXPECT_LE(rec["time"]["median_ci_s"][0].get<double>(), rec["time"]["median_s"].get<double>());
    EXPECT_GT(rec["time"]["median_s"].get<double>(), 0.0);
    EXPECT_TRUE(rec["verify"]["ran"].get<bool>());
    EXPECT_TRUE(rec["verify"]["ok"].get<bool>());
    EXPECT_TRUE(std::filesystem::exists(rec["images"]["shade"].get<std::string>()));
    if (!params.early_termination) {
      EXPECT_EQ(f.counters.voxels_tested, volume.voxel_count());
      EXPECT_TRUE(rec["visits"]["tested_exactly_once"].get<bool>());
    } else {
      EXPECT_TRUE(rec["visits"]["tested_front_set_exact"].get<bool>());
    }
  }
  // A rerun skips everything already present.
  const RunSummary again = run_experiment(cfg, opt);
  EXPECT_EQ(again.ran, 0u);
  EXPECT_EQ(again.skipped, 4u);
  EXPECT_EQ(read_json(cfg.output)["cases"].size(), 4u);
}

// timing.threshold_change: every case of a kernel with a preparation records the first image
// after a change from threshold + change to its own: fr_slice's layout serves it as it is, fr_bits
// derives its bits from the kept slice copy; a kernel without preparation records nothing; the
// next view of the class still reuses what the cache holds (the case's own threshold).
TEST(HarnessRun, ThresholdChangeRecord) {
  const std::string dir = temp_dir("threshold_change");
  json j = json::parse(R"({
    "experiment": "threshold_change",
    "setup": {"scenes": ["c60"], "seed": 3},
    "sweep": {"kernels": ["fr_slice", "fr_bits", "fr_ray"], "dims": 24,
              "views": [[3, 5, 7], [2, 5, 6]], "normals": "none", "shading": "none"},
    "timing": {"repetitions": 1, "threshold_change": 40},
    "verify": false
  })");
  j["output"] = dir + "/tc.json";
  const Config cfg = parse_config(j);
  RunOptions opt;
  opt.quiet = true;
  opt.command_line = "test";
  ASSERT_EQ(run_experiment(cfg, opt).ran, 6u);
  const json r = read_json(cfg.output);
  std::set<std::string> seen;
  for (const json& rec : r["cases"]) {
    const std::string kernel = rec["kernel"].get<std::string>();
    EXPECT_EQ(rec["case"]["timing"]["threshold_change"], 40.0);
    if (kernel == "fr_ray") {
      EXPECT_FALSE(rec.contains("threshold_change"));
      continue;
    }
    ASSERT_TRUE(rec.contains("threshold_change")) << kernel;
    const json& tc = rec["threshold_change"];
    EXPECT_EQ(tc["from"].get<double>(), rec["threshold"].get<double>() + 40);
    EXPECT_EQ(tc["prepare"], kernel == "fr_bits" ? "derived" : "served");
    if (kernel == "fr_slice") {
      EXPECT_EQ(tc["prepare_s"].get<double>(), 0.0);
    }
    EXPECT_GT(tc["first_frame_s"].get<double>(), 0.0);
    // The second view of the class is served by what the first case's change left.
    const bool second = !seen.insert(kernel).second;
    EXPECT_EQ(rec["prepared"]["reused"].get<bool>(), second) << kernel;
  }
  // Without the key, no record has the block.
  j.erase("timing");
  j["output"] = dir + "/plain.json";
  const Config plain = parse_config(j);
  ASSERT_EQ(run_experiment(plain, opt).ran, 6u);
  const json plain_results = read_json(plain.output);  // kept: the loop walks into it
  for (const json& rec : plain_results["cases"]) {
    EXPECT_FALSE(rec.contains("threshold_change"));
    EXPECT_FALSE(rec["case"]["timing"].contains("threshold_change"));
  }
}

// Resume reuses a record only when its resolved case and its context are this run's.
TEST(HarnessRun, ResumeOnlyWhatIsTheSame) {
  const std::string dir = temp_dir("resume");
  json j = json::parse(R"({
    "experiment": "resume",
    "setup": {"scenes": ["c60"]},
    "sweep": {"kernels": ["fr_ray", "full_scan"], "dims": 12, "views": [[1, 2, 3]]},
    "timing": {"repetitions": 2},
    "verify": false
  })");
  j["output"] = dir + "/resume.json";
  RunOptions opt;
  opt.quiet = true;
  opt.command_line = "first";
  EXPECT_EQ(run_experiment(parse_config(j), opt).ran, 2u);
  RunSummary s = run_experiment(parse_config(j), opt);
  EXPECT_EQ(s.ran, 0u);
  EXPECT_EQ(s.skipped, 2u);
  // Other repetitions, other verify: every case measured again, and the summary says why.
  j["timing"]["repetitions"] = 3;
  s = run_experiment(parse_config(j), opt);
  EXPECT_EQ(s.ran, 2u);
  EXPECT_NE(s.reuse_summary.find("2 with other timing.max_repetitions+timing.repetitions"),
            std::string::npos)
      << s.reuse_summary;
  j["verify"] = true;
  s = run_experiment(parse_config(j), opt);
  EXPECT_EQ(s.ran, 2u);
  EXPECT_NE(s.reuse_summary.find("with other verify"), std::string::npos) << s.reuse_summary;
  // A record measured at another commit is measured again; the other keeps its own context.
  json doc = read_json(cfg_output(j));
  json other = doc["contexts"][0];
  other["git_commit"] = std::string(40, '0');
  doc["contexts"].push_back(other);
  doc["cases"][1]["context"] = 1;
  std::ofstream(cfg_output(j)) << doc.dump();
  opt.command_line = "second";
  s = run_experiment(parse_config(j), opt);
  EXPECT_EQ(s.ran, 1u);
  EXPECT_EQ(s.skipped, 1u);
  EXPECT_NE(s.reuse_summary.find("1 measured with other git_commit"), std::string::npos)
      << s.reuse_summary;
  doc = read_json(cfg_output(j));
  ASSERT_EQ(doc["contexts"].size(), 2u);  // the reused record's and this run's
  EXPECT_EQ(doc["contexts"][doc["cases"][0]["context"].get<std::size_t>()]["command_line"],
            "first");
  EXPECT_EQ(doc["contexts"][doc["cases"][1]["context"].get<std::size_t>()]["command_line"],
            "second");
}

// Adaptive repetitions: a case settles at the first batch when any interval will do, and one
// that cannot settle takes max_repetitions samples and is marked noisy.
TEST(HarnessRun, AdaptiveRepetitions) {
  const std::string dir = temp_dir("adaptive");
  json j = json::parse(R"({
    "experiment": "adaptive",
    "setup": {"scenes": ["c60"]},
    "sweep": {"kernels": ["fr_ray"], "dims": 12, "views": [[1, 2, 3]]},
    "timing": {"repetitions": 2, "max_repetitions": 7, "ci_fraction": 1.0},
    "verify": false
  })");
  j["output"] = dir + "/adaptive.json";
  RunOptions opt;
  opt.quiet = true;
  run_experiment(parse_config(j), opt);
  json rec = read_json(cfg_output(j))["cases"][0];
  EXPECT_EQ(rec["time"]["all_s"].size(), 2u);
  EXPECT_FALSE(rec["noisy"].get<bool>());
  j["timing"]["ci_fraction"] = 1e-12;
  const RunSummary s = run_experiment(parse_config(j), opt);
  rec = read_json(cfg_output(j))["cases"][0];
  EXPECT_EQ(rec["time"]["all_s"].size(), 7u);  // 2 + 2 + 2 + 1
  EXPECT_TRUE(rec["noisy"].get<bool>());
  EXPECT_EQ(s.noisy, 1u);
  expect_config_error_text(R"({"experiment": "x", "setup": {"scenes": ["c60"]},
    "sweep": {"kernels": ["fr_ray"], "dims": 8, "views": [[1, 2, 3]]},
    "timing": {"repetitions": 5, "max_repetitions": 4}})",
                           "/timing/max_repetitions");
}

// Interleaved rounds: every case takes one batch per round, in config order (round 1 measures
// both cases before round 2 measures either), and one record per case holds the samples of every
// round; the last round adapts on all of them. Other rounds re-measure on resume; the bounds are
// refused.
TEST(HarnessRun, RoundsInterleaveCasesAndMergeSamples) {
  const std::string dir = temp_dir("rounds");
  json j = json::parse(R"({
    "experiment": "rounds",
    "setup": {"scenes": ["c60"]},
    "sweep": {"kernels": ["fr_ray", "fr_slice"], "dims": 12, "views": [[1, 2, 3]]},
    "timing": {"repetitions": 2, "rounds": 3, "ci_fraction": 1.0},
    "verify": false
  })");
  j["output"] = dir + "/rounds.json";
  RunOptions opt;
  testing::internal::CaptureStderr();
  RunSummary s = run_experiment(parse_config(j), opt);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(s.ran, 2u);
  std::vector<std::string> order;  // "round r/3 [i/2]" in the order the progress lines came
  std::size_t at = 0;
  while ((at = err.find("round ", at)) != std::string::npos) {
    order.push_back(err.substr(at, err.find(']', at) + 1 - at));
    ++at;
  }
  const std::vector<std::string> want = {"round 1/3 [1/2]", "round 1/3 [2/2]", "round 2/3 [1/2]",
                                         "round 2/3 [2/2]", "round 3/3 [1/2]", "round 3/3 [2/2]"};
  EXPECT_EQ(order, want) << err;
  json doc = read_json(cfg_output(j));
  ASSERT_EQ(doc["cases"].size(), 2u);
  for (const json& rec : doc["cases"]) {
    EXPECT_EQ(rec["time"]["all_s"].size(), 6u);  // 3 rounds x 2 (max_repetitions defaults to 6)
    EXPECT_EQ(rec["time"]["rounds"], 3);
    EXPECT_EQ(rec["noise"]["load_by_round"].size(), 3u);
    EXPECT_EQ(rec["case"]["timing"]["rounds"], 3);
  }
  // The last round adapts on every round's samples: up to max_repetitions, then noisy.
  j["timing"]["ci_fraction"] = 1e-12;
  j["timing"]["max_repetitions"] = 9;
  opt.quiet = true;
  s = run_experiment(parse_config(j), opt);
  EXPECT_EQ(s.ran, 2u);
  EXPECT_EQ(s.noisy, 2u);
  doc = read_json(cfg_output(j));
  for (const json& rec : doc["cases"]) EXPECT_EQ(rec["time"]["all_s"].size(), 9u);  // 6 + 2 + 1
  // One round again: measured anew, and the reason names the rounds.
  j["timing"].erase("rounds");
  j["timing"].erase("max_repetitions");
  s = run_experiment(parse_config(j), opt);
  EXPECT_EQ(s.ran, 2u);
  EXPECT_NE(s.reuse_summary.find("timing.rounds"), std::string::npos) << s.reuse_summary;
  doc = read_json(cfg_output(j));
  for (const json& rec : doc["cases"]) {
    EXPECT_EQ(rec["time"]["all_s"].size(), 2u);
    EXPECT_FALSE(rec["time"].contains("rounds"));
    EXPECT_FALSE(rec["case"]["timing"].contains("rounds"));
  }
  s = run_experiment(parse_config(j), opt);
  EXPECT_EQ(s.ran, 0u);  // one round resumes as before rounds existed
  const std::string head = R"({"experiment": "x", "setup": {"scenes": ["c60"]},
    "sweep": {"kernels": ["fr_ray"], "dims": 8, "views": [[1, 2, 3]]}, )";
  expect_config_error_text(head + R"("timing": {"rounds": 0}})", "/timing/rounds");
  expect_config_error_text(head + R"("timing": {"rounds": 101}})", "/timing/rounds");
  expect_config_error_text(head + R"("timing": {"repetitions": 2, "rounds": 3,
    "max_repetitions": 5}})",
                           "/timing/max_repetitions");
  expect_config_error_text(head + R"("timing": {"repetitions": 20, "rounds": 60}})",
                           "/timing/rounds");
}

TEST(HarnessRun, StopLeavesValidFileAndResumes) {
  const std::string dir = temp_dir("stop");
  json j = json::parse(R"({
    "experiment": "stop",
    "setup": {"scenes": ["spheres"]},
    "sweep": {"kernels": ["fr_ray"], "dims": 12, "views": "paper12"},
    "timing": {"repetitions": 1}
  })");
  j["output"] = dir + "/stop.json";
  const Config cfg = parse_config(j);
  ASSERT_EQ(cfg.cases.size(), 12u);
  std::atomic<bool> stop{true};  // as if SIGINT arrived before the first case
  RunOptions opt;
  opt.quiet = true;
  opt.stop = &stop;
  RunSummary s = run_experiment(cfg, opt);
  EXPECT_TRUE(s.interrupted);
  EXPECT_EQ(read_json(cfg.output)["cases"].size(), 0u);
  stop = false;
  s = run_experiment(cfg, opt);
  EXPECT_EQ(s.ran, 12u);
  EXPECT_EQ(read_json(cfg.output)["cases"].size(), 12u);
}

void expect_config_error(const std::string& text, const std::string& path) {
  try {
    parse_config(json::parse(text));
    ADD_FAILURE() << "accepted: " << text;
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), path) << e.what();
  }
}

TEST(Config, BadConfigsNameTheirPath) {
  const std::string base =
      R"("experiment": "x", "setup": {"scenes": ["c60"]}, "sweep": {"kernels": ["fr_ray"], "dims": 8, "views": [[1,2,3]]})";
  expect_config_error("{" + base + R"(, "colour": 1})", "/colour");
  expect_config_error(
      R"({"experiment": "x", "setup": {"scenes": ["c60"], "sed": 1}, "sweep": {"kernels": ["fr_ray"], "dims": 8, "views": [[1,2,3]]}})",
      "/setup/sed");
  expect_config_error(
      R"({"experiment": "x", "setup": {"scenes": ["c60"]}, "sweep": {"kernels": ["fr_ray"], "dims": [8, -1], "views": [[1,2,3]]}})",
      "/sweep/dims/1");
  expect_config_error(  // zero is not positive either (a lax "x < 0" check would let it through)
      R"({"experiment": "x", "setup": {"scenes": ["c60"]}, "sweep": {"kernels": ["fr_ray"], "dims": [8, 0], "views": [[1,2,3]]}})",
      "/sweep/dims/1");
  expect_config_error(
      R"({"experiment": "x", "setup": {"scenes": ["c60"]}, "sweep": {"kernels": ["warp_drive"], "dims": 8, "views": [[1,2,3]]}})",
      "/sweep/kernels/0");
  expect_config_error(
      R"({"experiment": "x", "setup": {"scenes": ["teapot"]}, "sweep": {"kernels": ["fr_ray"], "dims": 8, "views": [[1,2,3]]}})",
      "/setup/scenes/0");
  expect_config_error(
      R"({"experiment": "x", "setup": {"scenes": ["c60"]}, "sweep": {"kernels": ["fr_ray"], "dims": "8", "views": [[1,2,3]]}})",
      "/sweep/dims");
  expect_config_error(
      R"({"experiment": "x", "setup": {"scenes": ["c60"]}, "sweep": {"kernels": ["fr_ray"], "dims": 8, "views": [[0,0,0]]}})",
      "/sweep/views/0");
  expect_config_error(
      R"({"experiment": "x", "setup": {"scenes": ["c60"]}, "sweep": {"kernels": ["fr_ray"], "dims": 8, "views": [[1,2,3]], "threads": "all"}})",
      "/sweep/threads");
  expect_config_error(
      R"({"experiment": "x", "setup": {"scenes": ["c60"]}, "sweep": {"kernels": ["fr_ray"], "dims": 8, "views": [[1,2,3]]}, "timing": {"repetitions": 0}})",
      "/timing/repetitions");
  expect_config_error(
      R"({"setup": {"scenes": ["c60"]}, "sweep": {"kernels": ["fr_ray"], "dims": 8, "views": [[1,2,3]]}})",
      "/experiment");
}

TEST(Config, UnwritableOutputFailsBeforeAnyWork) {
  json j = json::parse(R"({"experiment": "x", "setup": {"scenes": ["c60"]},
                           "sweep": {"kernels": ["fr_ray"], "dims": 8, "views": [[1,2,3]]}})");
  j["output"] = "/proc/drc_cannot_write_here/x.json";
  const Config cfg = parse_config(j);
  RunOptions opt;
  opt.quiet = true;
  EXPECT_THROW(run_experiment(cfg, opt), ConfigError);
  EXPECT_FALSE(std::filesystem::exists(cfg.output));
}

TEST(Config, CartesianProduct) {
  const Config cfg = parse_config(json::parse(R"({"experiment": "x",
      "setup": {"scenes": ["c60", "molecule"]},
      "sweep": {"kernels": ["fr_ray"], "dims": [8, 12], "views": ["paper12", [1, 0, 0]],
                "threads": [1, 2], "precision": [64, 1024]}})"));
  // 2 scenes x 2 dims x 1 kernel x (12 views x 2 S + 1 integer view x 1) x 2 threads
  EXPECT_EQ(cfg.cases.size(), 2u * 2u * (12u * 2u + 1u) * 2u);
  std::set<std::string> ids;
  for (const Case& c : cfg.cases) ids.insert(c.id);
  EXPECT_EQ(ids.size(), cfg.cases.size());
}

}  // namespace
}  // namespace drc
