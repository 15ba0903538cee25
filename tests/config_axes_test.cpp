// Configs from one axis table (harness/experiment/config.cpp): a sweep axis that no selected kernel
// or projection reads is refused with its JSON path and who would read it, instead of being
// silently dropped; the same axis with a kernel or projection that reads it is accepted; the key
// list (`drc run --explain`) names every axis with its readers from the registry.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "harness/experiment/config.hpp"

namespace drc {
namespace {

std::string outcome(const std::string& kernels, const std::string& extra) {
  try {
    const Config cfg = parse_config(nlohmann::json::parse(
        R"({"experiment": "axes", "setup": {"scenes": ["c60"]}, "sweep": {"kernels": )" + kernels +
        R"(, "dims": 8, "views": [[1, 2, 3]])" + extra + "}}"));
    return "accepted " + std::to_string(cfg.cases.size());
  } catch (const ConfigError& e) {
    return e.path() + " | " + e.what();
  }
}

TEST(ConfigAxes, AnAxisNoSelectedKernelReadsIsAnErrorNamingItsPath) {
  const std::string step = outcome(R"(["fr_ray"])", R"(, "step": [0.5, 0.25])");
  EXPECT_EQ(step.rfind("/sweep/step |", 0), 0u) << step;
  EXPECT_NE(step.find("raymarch"), std::string::npos) << step;  // who reads it, from the registry
  EXPECT_EQ(outcome(R"(["fr_ray", "raymarch"])", R"(, "step": [0.5, 0.25])"), "accepted 3");

  const std::string mu = outcome(R"(["fr_ray"])", R"(, "attenuation": 0.1)");
  EXPECT_EQ(mu.rfind("/sweep/attenuation |", 0), 0u) << mu;
  EXPECT_EQ(outcome(R"(["fr_ray"])", R"(, "projection": "xray", "attenuation": [0, 0.1])"),
            "accepted 2");

  EXPECT_EQ(outcome(R"(["fr_ray"])", R"(, "skip": "none")").rfind("/sweep/skip |", 0), 0u);
  EXPECT_EQ(outcome(R"(["fr_ray"])", R"(, "supersample": 2)").rfind("/sweep/supersample |", 0), 0u);
  EXPECT_EQ(outcome(R"(["dda"])", R"(, "warp": "bilinear")").rfind("/sweep/warp |", 0), 0u);
  EXPECT_EQ(outcome(R"(["fr_ray"])", R"(, "precision": 64)").rfind("/sweep/precision |", 0), 0u);
  EXPECT_EQ(outcome(R"(["fr_ray"])", R"(, "opacity_threshold": 0.5)")
                .rfind("/sweep/opacity_threshold |", 0),
            0u);
}

TEST(ConfigAxes, TheKeyListComesFromTheTable) {
  const std::string keys = config_defaults();
  for (const char* key : {"/sweep/precision", "/sweep/step", "/sweep/skip", "/sweep/attenuation",
                          "/sweep/supersample", "/timing/repetitions", "/setup/scenes"}) {
    EXPECT_NE(keys.find(key), std::string::npos) << key;
  }
  EXPECT_NE(keys.find("read by kernels that march: raymarch"), std::string::npos) << keys;
}

}  // namespace
}  // namespace drc
