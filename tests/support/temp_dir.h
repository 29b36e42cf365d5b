// A fresh directory under the system's temporary directory, removed with everything in it when
// the object goes (for tests that need real files: stores, key files, plots).
#pragma once

#include <filesystem>
#include <random>
#include <string>
#include <system_error>

namespace vigil::test {

struct TempDir {
  std::filesystem::path path;
  explicit TempDir(const std::string& prefix = "vigil-test-") {
    std::random_device rd;
    path = std::filesystem::temp_directory_path() / (prefix + std::to_string(rd()) + std::to_string(rd()));
    std::filesystem::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

}  // namespace vigil::test
