// Effects in configs: the projection as a `drc run` sweep axis, scenes declaring the
// projection they call for, refusals up front, and records that list only the stages that ran.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "harness/experiment/config.hpp"
#include "harness/experiment/runner.hpp"
#include "harness/render/render.hpp"
#include "harness/scenes/scene.hpp"
#include "harness/verify/projection_verify.hpp"

namespace drc {
namespace {

using nlohmann::json;

Config config(const std::string& sweep_extra, const std::string& scenes = R"(["c60"])",
              const std::string& kernels = R"(["fr_ray"])") {
  return parse_config(json::parse(R"({"experiment": "fx", "setup": {"scenes": )" + scenes +
                                  R"(}, "sweep": {"kernels": )" + kernels +
                                  R"(, "dims": 8, "views": [[1,2,3]])" + sweep_extra + "}}"));
}

std::string config_error_path(const std::string& sweep_extra,
                              const std::string& scenes = R"(["c60"])",
                              const std::string& kernels = R"(["fr_ray"])") {
  try {
    config(sweep_extra, scenes, kernels);
  } catch (const ConfigError& e) {
    return e.path() + " | " + e.what();
  }
  return "accepted";
}

TEST(EffectsConfig, ProjectionAxisExpandsWithEachProjectionsDefaultStages) {
  const Config cfg = config(R"(, "projection": ["first_hit", "mip", "xray", "composite"])");
  ASSERT_EQ(cfg.cases.size(), 4u);
  std::set<std::string> ids;
  for (const Case& c : cfg.cases) {
    ids.insert(c.id);
    const ImageEffects d = default_effects(c.params.projection);
    EXPECT_EQ(c.effects.normals, d.normals) << c.id;
    EXPECT_EQ(c.effects.shading, d.shading) << c.id;
  }
  EXPECT_EQ(ids.size(), 4u);
  EXPECT_EQ(cfg.cases[0].params.projection, Projection::first_hit);
  EXPECT_EQ(cfg.cases[3].params.projection, Projection::composite);
}

TEST(EffectsConfig, ScenesDeclareTheirProjection) {
  // A cloud calls for mip by default, c60 for a first hit; a scene's "projection" key overrides.
  const Config cfg = config("", R"(["c60", "cloud", {"name": "spheres", "projection": "xray"}])");
  ASSERT_EQ(cfg.cases.size(), 3u);
  EXPECT_EQ(cfg.cases[0].params.projection, Projection::first_hit);
  EXPECT_EQ(cfg.cases[1].params.projection, Projection::mip);
  EXPECT_EQ(cfg.cases[2].params.projection, Projection::xray);
  // "scene" and the scene's own projection named explicitly are one case, not two.
  EXPECT_EQ(config(R"(, "projection": ["scene", "first_hit"])").cases.size(), 1u);
}

TEST(EffectsConfig, ParametersOnlyMultiplyTheProjectionsThatUseThem) {
  const Config cfg =
      config(R"(, "projection": ["first_hit", "xray", "composite"], "attenuation": [0, 0.01],
                               "opacity_threshold": [0.9, 2], "transfer_function": "0:0:0:0:0;255:1:1:1:0.5")");
  ASSERT_EQ(cfg.cases.size(), 5u);  // 1 first_hit + 2 xray + 2 composite
  int xray = 0, composite = 0;
  for (const Case& c : cfg.cases) {
    if (c.params.projection == Projection::xray) ++xray;
    if (c.params.projection == Projection::composite) {
      ++composite;
      EXPECT_EQ(c.params.transfer.points.size(), 2u);
    }
  }
  EXPECT_EQ(xray, 2);
  EXPECT_EQ(composite, 2);
}

TEST(EffectsConfig, RefusalsNameTheirPathBeforeAnyWork) {
  EXPECT_NE(config_error_path(R"(, "projection": "maximum")").find("/sweep/projection |"),
            std::string::npos);
  // dda serves first_hit only: the request is refused naming kernel and projection.
  const std::string dda = config_error_path(R"(, "projection": "mip")", R"(["c60"])", R"(["dda"])");
  EXPECT_NE(dda.find("/sweep/projection |"), std::string::npos) << dda;
  EXPECT_NE(dda.find("dda"), std::string::npos) << dda;
  EXPECT_NE(dda.find("mip"), std::string::npos) << dda;
  // A scene's default projection that the kernel cannot serve is blamed on the kernels.
  EXPECT_NE(config_error_path("", R"(["cloud"])", R"(["dda"])").find("/sweep/kernels |"),
            std::string::npos);
  // Normals asked for a projection without a surface.
  EXPECT_NE(
      config_error_path(R"(, "projection": "mip", "normals": "forward")").find("/sweep/normals |"),
      std::string::npos);
  EXPECT_NE(config_error_path(
                R"(, "projection": "composite", "transfer_function": "1:0:0:0:0;0:1:1:1:1")")
                .find("/sweep/transfer_function |"),
            std::string::npos);
  EXPECT_NE(config_error_path(R"(, "attenuation": -1)").find("/sweep/attenuation"),
            std::string::npos);
  EXPECT_NE(config_error_path("", R"([{"name": "c60", "projection": "glow"}])")
                .find("/setup/scenes/0/projection |"),
            std::string::npos);
}

// /sweep/fr_depth (the FR half-step bias, issue 16): multiplies only ray-space first-hit cases,
// names its cases, refuses an unknown value with its path.
TEST(EffectsConfig, FrDepthAxis) {
  const Config cfg =
      config(R"(, "fr_depth": ["centre", "entry"])", R"(["c60"])", R"(["fr_ray", "dda"])");
  ASSERT_EQ(cfg.cases.size(), 3u);  // fr_ray x 2, dda x 1
  int entry = 0;
  for (const Case& c : cfg.cases) {
    if (c.effects.fr_depth == FrDepth::entry) {
      ++entry;
      EXPECT_EQ(c.kernel, "fr_ray");
      EXPECT_NE(c.id.find("|dentry"), std::string::npos) << c.id;
    }
  }
  EXPECT_EQ(entry, 1);
  EXPECT_NE(config_error_path(R"(, "fr_depth": "middle")").find("/sweep/fr_depth"),
            std::string::npos);
  // The scene parameter value=V makes a binary scene; out of range is refused at load.
  EXPECT_EQ(config("", R"([{"name": "c60", "params": {"value": 220}}])").cases.size(), 1u);
}

TEST(EffectsConfig, RecordsListOnlyTheStagesThatRanAndVerifyEveryProjection) {
  const auto dir = std::filesystem::temp_directory_path() / "drc_test_effects_config";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  json j = json::parse(R"({"experiment": "fx", "setup": {"scenes": ["molecule"]},
      "sweep": {"kernels": ["fr_ray", "full_scan"], "dims": 24, "views": [[3, -5, 7]],
                "projection": ["first_hit", "mip", "xray", "composite"]},
      "timing": {"repetitions": 1}})");
  j["output"] = (dir / "fx.json").string();
  const Config cfg = parse_config(j);
  RunOptions opt;
  opt.quiet = true;
  const RunSummary s = run_experiment(cfg, opt);
  EXPECT_EQ(s.ran, 8u);
  EXPECT_EQ(s.verify_failures, 0u);
  std::ifstream in(cfg.output);
  const json r = json::parse(in);
  for (const json& rec : r["cases"]) {
    const std::string p = rec["effects"]["projection"];
    SCOPED_TRACE(rec["id"].get<std::string>());
    EXPECT_TRUE(rec["verify"]["ok"].get<bool>()) << rec["verify"].dump();
    if (p == "first_hit") {
      // Lambert shading runs inside the warp (it only feeds on the warp's normals), timed with it.
      EXPECT_TRUE(rec["stages_s"].contains("normals"));
      EXPECT_TRUE(rec["stages_s"].contains("warp+shade"));
      EXPECT_FALSE(rec["stages_s"].contains("warp") || rec["stages_s"].contains("shade"));
      EXPECT_EQ(rec["effects"]["shading"], "lambert");
    } else {
      EXPECT_TRUE(rec["stages_s"].contains("warp"));
      EXPECT_FALSE(rec["stages_s"].contains("normals"));
      EXPECT_FALSE(rec["effects"].contains("normals"));
      if (p == "composite") {
        EXPECT_FALSE(rec["stages_s"].contains("shade"));
        EXPECT_TRUE(rec["effects"].contains("transfer_function"));
      } else {
        EXPECT_EQ(rec["effects"]["shading"], "grey");
      }
    }
    // mip and xray test every voxel exactly once (the rays tile the volume).
    if (p == "mip" || p == "xray") {
      EXPECT_EQ(rec["visits"]["histogram"]["1"], 24 * 24 * 24);
    }
  }
}

TEST(EffectsConfig, ProjectionVerifierCatchesABrokenImage) {
  const Dims dims{12, 10, 9};
  const Volume volume = voxelize(make_scene("molecule", dims, 2), dims);
  const View view(dims, IVec3{5, -3, 2});
  const Screen screen = make_screen(view, 0);
  const KernelInfo& kernel = find_kernel("fr_ray");
  for (Projection p : {Projection::mip, Projection::xray, Projection::composite}) {
    RenderParams params;
    params.projection = p;
    complete_params(params, volume);
    const KernelInput in{volume, view, screen, params, nullptr};
    VisitCounts visits(volume.voxel_count());
    Frame frame = render_frame(kernel, in, {}, &visits);
    VisitReport report;
    EXPECT_EQ(verify_projection(kernel, in, {}, frame.rays, visits, report), "")
        << projection_name(p);
    // One ray's result changed: the verifier must name it.
    if (p == Projection::mip) {
      std::size_t ray = 0;
      while (ray < frame.rays.depth.size() && frame.rays.depth[ray] < 0) ++ray;
      ASSERT_LT(ray, frame.rays.depth.size());
      frame.rays.value[ray] += 1.0f;
    }
    if (p == Projection::xray) {
      ASSERT_FALSE(frame.rays.sum.empty());
      frame.rays.sum[frame.rays.sum.size() / 2] += 1;
    }
    if (p == Projection::composite) {
      std::size_t ray = 0;
      while (4 * ray < frame.rays.rgba.size() && frame.rays.rgba[4 * ray + 3] == 0.0) ++ray;
      ASSERT_LT(4 * ray, frame.rays.rgba.size());
      frame.rays.rgba[4 * ray + 3] *= 0.5;
    }
    EXPECT_NE(verify_projection(kernel, in, {}, frame.rays, visits, report), "")
        << projection_name(p);
  }
}

}  // namespace
}  // namespace drc
