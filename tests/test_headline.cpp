// README.md's headline table is the one `shakearray paper` computes: the test computes the
// paper's Sections 3-5 on the built-in default, designed and calibrated TVC, and holds the README's copy (between the
// headline markers) equal to headline_markdown(), digit for digit, so that the README and
// the report cannot drift apart.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "shakearray/experiments/paper/paper.hpp"
#include "shakearray/experiments/paper/paper_report.hpp"

namespace shakearray::paper {
namespace {

std::string readme_block(const std::string& begin, const std::string& end) {
  std::ifstream in(std::filesystem::path(SHAKEARRAY_SOURCE_DIR) / "README.md");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  const auto a = text.find(begin), b = text.find(end);
  if (a == std::string::npos || b == std::string::npos || b < a) return "(markers not found in README.md)";
  return text.substr(a + begin.size(), b - a - begin.size());
}

TEST(Headline, ReadmeTableIsTheOneThePaperComputes) {
  const Config config;
  const TimeSection tvc = compute_time_section(config);
  const CompensationSection cs = compute_compensation_section(config, tvc);
  const CalibratedSection cal = compute_calibrated_section(config);
  ASSERT_TRUE(cal.failure.empty()) << cal.failure;
  EXPECT_EQ(readme_block("<!-- headline:begin (tests/test_headline.cpp) -->\n", "<!-- headline:end -->"),
            headline_markdown(cs.headline, &cal.compensation.headline));
}

}  // namespace
}  // namespace shakearray::paper
