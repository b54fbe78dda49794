// Figures drawn one Python process each (run_tool alone) and by a FigureBatch's long-lived
// processes are the same files; a batch removes the data it was asked to once drawn.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <fstream>
#include <sstream>

#include "shakearray/experiments/output/figures.hpp"
#include "shakearray/experiments/output/output.hpp"
#include "temp_folder.hpp"

namespace shakearray {
namespace {

std::string bytes(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

class Figures : public TempFolderTest {
 protected:
  Figures() : TempFolderTest("figures") {}
  BodeFigure figure(const std::string& png) const {
    BodeFigure b;
    b.csv = dir_ / "h.csv";
    b.png = dir_ / png;
    b.title = "a first-order lag";
    b.curves = {{"H11", "1 / (1 + s / 2 pi 5 Hz)"}};
    return b;
  }
  void write_data() const {
    std::vector<double> f;
    ComplexColumn c;
    c.prefix = "H11";
    for (int k = 0; k < 200; ++k) {
      f.push_back(0.1 * std::pow(10.0, 3.0 * k / 199.0));
      c.values.push_back(1.0 / std::complex<double>(1.0, f.back() / 5.0));
    }
    write_complex_csv(dir_ / "h.csv", f, {c});
  }
};

TEST_F(Figures, ABatchDrawsTheSameFilesAsOneProcessAFigure) {
  write_data();
  draw_bode(figure("alone.png"));
  {
    FigureBatch batch(2);
    draw_bode(figure("batch1.png"));
    draw_bode(figure("batch2.png"));
    draw_bode(figure("batch3.png"));
    remove_after_figures(dir_ / "h.csv");
    EXPECT_TRUE(std::filesystem::exists(dir_ / "h.csv"));  // still read by the figures
    batch.finish();
  }
  EXPECT_FALSE(std::filesystem::exists(dir_ / "h.csv"));
  const std::string alone = bytes(dir_ / "alone.png");
  ASSERT_GT(alone.size(), 10000u);
  for (const char* png : {"batch1.png", "batch2.png", "batch3.png"}) EXPECT_EQ(bytes(dir_ / png), alone) << png;
}

TEST_F(Figures, AFailedFigureInABatchThrowsAtFinishNamingItsScript) {
  FigureBatch batch(1);
  BodeFigure b = figure("none.png");
  b.csv = dir_ / "absent.csv";
  draw_bode(b);  // queued: its failure comes at finish
  try {
    batch.finish();
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("tools/bode.py failed"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir_ / "none.png"));
}

}  // namespace
}  // namespace shakearray
