// Every input of the fuzz corpus (fuzz/corpus/) and every crasher kept (fuzz/regressions/)
// through the fuzz targets' entry points: the parsers refuse or accept each, and nothing
// else happens (a crash, a stray exception, a sanitizer report in the sanitizer build).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include "../fuzz/entries.hpp"

namespace shakearray {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> inputs(const std::string& target) {
  std::vector<fs::path> out;
  for (const char* kind : {"corpus", "regressions"}) {
    const fs::path dir = fs::path(SHAKEARRAY_SOURCE_DIR) / "fuzz" / kind / target;
    if (!fs::is_directory(dir)) continue;
    for (const auto& e : fs::directory_iterator(dir))
      if (e.is_regular_file()) out.push_back(e.path());
  }
  return out;
}

void replay(const std::string& target, void (*entry)(const std::uint8_t*, std::size_t)) {
  const std::vector<fs::path> files = inputs(target);
  ASSERT_FALSE(files.empty()) << "no fuzz inputs for " << target;
  for (const fs::path& p : files) {
    SCOPED_TRACE(p.string());
    std::ifstream f(p, std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    EXPECT_NO_THROW(entry(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
  }
  // And the empty input.
  EXPECT_NO_THROW(entry(nullptr, 0));
}

TEST(FuzzReplay, RecordParserTakesEveryKeptInput) { replay("record", &fuzz::record); }
TEST(FuzzReplay, ConfigParserTakesEveryKeptInput) { replay("config", &fuzz::config); }
TEST(FuzzReplay, LabTextReaderTakesEveryKeptInput) { replay("lab_text", &fuzz::lab_text); }
TEST(FuzzReplay, DriveFileParserTakesEveryKeptInput) { replay("drive", &fuzz::drive); }
TEST(FuzzReplay, SuiteParserTakesEveryKeptInput) { replay("suite", &fuzz::suite); }
TEST(FuzzReplay, LabExportReaderTakesEveryKeptInput) { replay("lab_export", &fuzz::lab_export); }
TEST(FuzzReplay, LabLvmReaderTakesEveryKeptInput) { replay("lab_lvm", &fuzz::lab_lvm); }
TEST(FuzzReplay, LabH5ReaderTakesEveryKeptInput) { replay("lab_h5", &fuzz::lab_h5); }
TEST(FuzzReplay, LabMatReaderTakesEveryKeptInput) { replay("lab_mat", &fuzz::lab_mat); }
TEST(FuzzReplay, IdentifyPipelineTakesEveryKeptInput) { replay("identify", &fuzz::identify_pipeline); }

}  // namespace
}  // namespace shakearray
