#include "common/io/install_layout.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace fs = std::filesystem;

namespace {

// Runs `program` with VSGRASP_DATA_DIR unset (or set to `data_dir_env`) and
// returns its two lines: the executable's folder and the data folder.
std::pair<std::string, std::string> Probe(const fs::path& program,
                                          const std::string& data_dir_env = "") {
  const std::string env = data_dir_env.empty() ? "env -u VSGRASP_DATA_DIR "
                                               : "env VSGRASP_DATA_DIR=" + data_dir_env + " ";
  FILE* pipe = popen((env + "'" + program.string() + "'").c_str(), "r");
  EXPECT_NE(pipe, nullptr);
  std::string out;
  std::array<char, 4096> buffer;
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) out.append(buffer.data(), n);
  EXPECT_EQ(pclose(pipe), 0) << program;
  const size_t newline = out.find('\n');
  EXPECT_NE(newline, std::string::npos) << out;
  return {out.substr(0, newline), out.substr(newline + 1, out.size() - newline - 2)};
}

class InstallLayoutTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char name[] = "/tmp/vsgrasp_install_layout_XXXXXX";
    ASSERT_NE(mkdtemp(name), nullptr);
    root_ = name;
  }
  void TearDown() override { fs::remove_all(root_); }

  // A copy of the probe at <prefix>/bin/install_layout_probe.
  fs::path InstallProbe(const fs::path& prefix) {
    fs::create_directories(prefix / "bin");
    const fs::path to = prefix / "bin" / "install_layout_probe";
    fs::copy_file(fs::path(VSGRASP_TEST_BIN_DIR) / "install_layout_probe", to);
    return to;
  }

  fs::path root_;
};

TEST_F(InstallLayoutTest, AProgramOfTheBuildTreeReadsTheSourceTree) {
  const auto [exe_dir, data_dir] = Probe(fs::path(VSGRASP_TEST_BIN_DIR) / "install_layout_probe");
  EXPECT_EQ(fs::canonical(exe_dir), fs::canonical(VSGRASP_TEST_BIN_DIR));
  EXPECT_EQ(data_dir, VSGRASP_SOURCE_DIR);
}

TEST_F(InstallLayoutTest, AnInstalledProgramReadsShareVsgraspBesideItsBin) {
  const fs::path prefix = root_ / "usr";
  fs::create_directories(prefix / "share" / "vsgrasp");
  const auto [exe_dir, data_dir] = Probe(InstallProbe(prefix));
  EXPECT_EQ(exe_dir, (prefix / "bin").string());
  EXPECT_EQ(data_dir, (prefix / "share" / "vsgrasp").string());  // normalized: no "bin/.."
}

TEST_F(InstallLayoutTest, TheTreeIsRelocatable) {
  // The same installed tree moved elsewhere (a dpkg -x root, a copied prefix).
  fs::create_directories(root_ / "a" / "share" / "vsgrasp");
  InstallProbe(root_ / "a");
  fs::rename(root_ / "a", root_ / "b");
  const auto [exe_dir, data_dir] = Probe(root_ / "b" / "bin" / "install_layout_probe");
  EXPECT_EQ(data_dir, (root_ / "b" / "share" / "vsgrasp").string());
}

TEST_F(InstallLayoutTest, WithoutShareVsgraspAProgramFallsBackToTheSourceTree) {
  const auto [exe_dir, data_dir] = Probe(InstallProbe(root_ / "bare"));
  EXPECT_EQ(data_dir, VSGRASP_SOURCE_DIR);
}

TEST_F(InstallLayoutTest, TheEnvironmentOverridesBoth) {
  fs::create_directories(root_ / "usr" / "share" / "vsgrasp");
  const auto [exe_dir, data_dir] = Probe(InstallProbe(root_ / "usr"), "/opt/robot-data");
  EXPECT_EQ(data_dir, "/opt/robot-data");
}

TEST(InstallLayout, DataPathJoinsTheRelativePath) {
  unsetenv("VSGRASP_DATA_DIR");
  EXPECT_EQ(vsgrasp::io::DataPath("config/sim.launch"),
            vsgrasp::io::DataDir() + "/config/sim.launch");
  EXPECT_TRUE(fs::exists(vsgrasp::io::DataPath("config/sim.launch")));
  EXPECT_EQ(vsgrasp::io::ExecutablePath("fallback").find('/'), 0u);
}

}  // namespace
