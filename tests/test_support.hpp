#pragma once

#include <filesystem>
#include <string>

namespace roomcast::test {

// The checkout's root and its public test models (tests/models).
std::filesystem::path source_dir();
std::filesystem::path models_dir();

// The whole of a file's bytes; empty when it cannot be read.
std::string read_file(const std::filesystem::path& file);

// A fresh, empty folder for one test, removed when the object goes.
class temp_dir {
 public:
  temp_dir();
  ~temp_dir();
  temp_dir(const temp_dir&) = delete;
  temp_dir& operator=(const temp_dir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  // Writes `text` to path()/name and returns the full path.
  std::filesystem::path write(const std::string& name, const std::string& text) const;

 private:
  std::filesystem::path path_;
};

}  // namespace roomcast::test
