#include "trial_claims.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "muons/error.hpp"

using muons::sim::TrialClaims;

// Processes drawing from one counter at once get every index exactly once between them.
TEST(TrialClaims, ProcessesDrawingAtOnceGetEachIndexOnce) {
  constexpr std::size_t kIndices = 600;
  constexpr int kProcesses = 3;
  std::string counter_path;
  std::vector<std::string> outputs;
  {
    const TrialClaims counter = TrialClaims::create();
    counter_path = counter.path();
    ASSERT_TRUE(std::filesystem::exists(counter_path));
    std::vector<pid_t> children;
    for (int p = 0; p < kProcesses; ++p) {
      outputs.push_back(testing::TempDir() + "muons-claims-" + std::to_string(getpid()) + "-" + std::to_string(p));
      const pid_t pid = fork();
      ASSERT_GE(pid, 0);
      if (pid == 0) {
        int code = 0;
        try {
          TrialClaims mine(counter_path);  // as a worker opens it
          std::ofstream out(outputs.back());
          for (std::size_t k = mine.next(); k < kIndices; k = mine.next()) out << k << "\n";
          code = out ? 0 : 2;
        } catch (...) {
          code = 3;
        }
        _exit(code);
      }
      children.push_back(pid);
    }
    for (const pid_t pid : children) {
      int status = 0;
      ASSERT_EQ(waitpid(pid, &status, 0), pid);
      EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    }
  }
  EXPECT_FALSE(std::filesystem::exists(counter_path)) << "the counter outlived its creator";
  std::map<std::size_t, int> seen;
  for (const std::string& path : outputs) {
    std::ifstream in(path);
    for (std::size_t k; in >> k;) ++seen[k];
    std::filesystem::remove(path);
  }
  ASSERT_EQ(seen.size(), kIndices);
  EXPECT_EQ(seen.begin()->first, 0u);
  EXPECT_EQ(seen.rbegin()->first, kIndices - 1);
  for (const auto& [k, n] : seen) EXPECT_EQ(n, 1) << "index " << k << " handed out " << n << " times";
}

TEST(TrialClaims, AMissingCounterNamesTheOption) {
  try {
    TrialClaims claims("/nonexistent/muons-claims");
    FAIL() << "opened a counter that does not exist";
  } catch (const muons::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--claims"), std::string::npos) << e.what();
  }
}
