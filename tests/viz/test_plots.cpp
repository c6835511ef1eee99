// Plots render off-screen from small CSV files.
#include <gtest/gtest.h>

#include <fstream>

#include "sloshsph/viz/plots.hpp"
#include "test_support.hpp"

namespace sloshsph::viz {
namespace {

// Share of pixels that are not (nearly) white: a rendered chart has lines, text and axes.
double inked_fraction(const Image& image) {
  std::size_t inked = 0;
  for (std::size_t p = 0; p < image.rgb.size(); p += 3) {
    if (image.rgb[p] < 200 || image.rgb[p + 1] < 200 || image.rgb[p + 2] < 200) ++inked;
  }
  return static_cast<double>(inked) / static_cast<double>(image.rgb.size() / 3);
}

TEST(Plots, ReadCsvParsesHeaderAndColumns) {
  const CsvTable table = read_csv(testing::test_data_dir() / "pressures.csv");
  ASSERT_EQ(table.names.size(), 13u);
  EXPECT_EQ(table.names[1], "C01_U");
  ASSERT_NE(table.column("C06_L"), nullptr);
  EXPECT_EQ(table.column("t")->size(), 101u);
  EXPECT_EQ(table.column("C07_U"), nullptr);
}

TEST(Plots, ReadCsvRejectsMalformedRows) {
  const auto dir = testing::scratch_dir("plots_bad_csv");
  std::ofstream(dir / "bad.csv") << "t,a\n0,1\n0.1,oops\n";
  EXPECT_THROW(read_csv(dir / "bad.csv"), std::runtime_error);
}

TEST(Plots, PressureHistoriesRender) {
  const auto dir = testing::scratch_dir("plots_pressures");
  OffscreenContext context(64, 64);
  plot_pressure_histories(context, read_csv(testing::test_data_dir() / "pressures.csv"),
                          dir / "pressure_histories.png", {1200, 600});
  const Image image = read_png(dir / "pressure_histories.png");
  EXPECT_EQ(image.width, 1200);
  EXPECT_EQ(image.height, 600);
  EXPECT_GT(inked_fraction(image), 0.01);
}

TEST(Plots, AnalyticCheckRenders) {
  const auto dir = testing::scratch_dir("plots_analytic");
  OffscreenContext context(64, 64);
  plot_analytic_check(context, read_csv(testing::test_data_dir() / "analytic_check.csv"),
                      dir / "analytic_check.png", {900, 450});
  const Image image = read_png(dir / "analytic_check.png");
  EXPECT_EQ(image.width, 900);
  EXPECT_GT(inked_fraction(image), 0.005);
}

}  // namespace
}  // namespace sloshsph::viz
