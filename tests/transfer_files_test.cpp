// Transfer functions by name and from ParaView colour map JSON (issue 18).
#include "harness/io/transfer_files.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace drc {
namespace {

TEST(TransferFiles, PresetsSpanTheRangeAndAreValid) {
  for (const std::string& name : transfer_preset_names()) {
    const TransferFunction tf = transfer_preset(name, 10, 250);
    EXPECT_NO_THROW(tf.check()) << name;
    EXPECT_EQ(tf.points.front().value, 10) << name;
    EXPECT_EQ(tf.points.back().value, 250) << name;
    EXPECT_EQ(tf(10)[3], 0) << name << ": transparent at the low end";
    EXPECT_GT(tf(250)[3], 0.5) << name;
  }
  EXPECT_THROW(transfer_preset("rainbow", 0, 1), std::invalid_argument);
}

TEST(TransferFiles, ParaViewColourMapRescaledToTheVolume) {
  const auto path =
      std::filesystem::temp_directory_path() / ("drc_cmap_" + std::to_string(::getpid()) + ".json");
  std::ofstream(path) << R"([{"Name": "test", "ColorSpace": "RGB",
      "RGBPoints": [-1, 0, 0, 1,  0, 0, 1, 0,  1, 1, 0, 0],
      "Points": [-1, 0, 0.5, 0,  1, 0.8, 0.5, 0]}])";
  const TransferFunction tf = read_paraview_colormap(path.string(), 0, 200);
  ASSERT_EQ(tf.points.size(), 3u);
  EXPECT_EQ(tf.points[1].value, 100);
  EXPECT_EQ(tf.points[1].g, 1);
  EXPECT_NEAR(tf.points[1].alpha, 0.4, 1e-12);
  EXPECT_NEAR(tf(200)[0], 1, 1e-12);
  std::ofstream(path) << R"({"RGBPoints": [0, 0, 0])";
  EXPECT_THROW(read_paraview_colormap(path.string(), 0, 1), std::invalid_argument);
  std::ofstream(path) << R"({"RGBPoints": [0, 0, 0]})";
  EXPECT_THROW(read_paraview_colormap(path.string(), 0, 1), std::invalid_argument);
  std::ofstream(path) << R"({"RGBPoints": [1, 0, 0, 0, 0, 1, 1, 1]})";  // decreasing
  EXPECT_THROW(read_paraview_colormap(path.string(), 0, 1), std::invalid_argument);
  std::ofstream(path) << R"({"Name": "no points"})";
  EXPECT_THROW(read_paraview_colormap(path.string(), 0, 1), std::invalid_argument);
  std::filesystem::remove(path);
  EXPECT_THROW(read_paraview_colormap(path.string(), 0, 1), std::invalid_argument);
}

}  // namespace
}  // namespace drc
