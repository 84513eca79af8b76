// Helpers of the end-to-end tests that run the oddsweep executable: a shell command's exit
// code (128 + signal when killed, as a shell reports it) and what it printed, a file's text,
// and a fresh folder for a test's files.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace oddsweep::test_support {

inline int shell(const std::string& command) {
  const int status = std::system(command.c_str());
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return WEXITSTATUS(status);
}

/// A shell command's exit code (as shell()) and what it printed, stdout and stderr together.
struct ShellOutput {
  int code = -1;
  std::string output;
};

inline ShellOutput shell_output(const std::string& command) {
  ShellOutput ran;
  FILE* pipe = popen(("(" + command + ") 2>&1").c_str(), "r");
  if (!pipe) return ran;
  char buffer[4096];
  std::size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) ran.output.append(buffer, n);
  const int status = pclose(pipe);
  ran.code = WIFSIGNALED(status) ? 128 + WTERMSIG(status) : WEXITSTATUS(status);
  return ran;
}

inline std::string read_text(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), {}};
}

/// Whose files a test folder holds: the test file's (its suite's set-up) or one test's.
enum class FolderOf { suite, test };

/// A new, empty folder TMPDIR/oddsweep_<name>_<pid>[_<test>]: one per process, as ctest runs
/// the tests of a file in processes of their own (FolderOf::test adds the running test's name).
inline std::filesystem::path fresh_test_folder(const std::string& name,
                                               FolderOf of = FolderOf::suite) {
  std::string leaf = "oddsweep_" + name + "_" + std::to_string(::getpid());
  if (of == FolderOf::test) {
    leaf += std::string("_") + ::testing::UnitTest::GetInstance()->current_test_info()->name();
  }
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / leaf;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace oddsweep::test_support
