#include "tests/fuzz/fuzz_files.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string_view>
#include <utility>

namespace dpba::fuzz {

FuzzFiles::FuzzFiles(std::vector<std::string> names)
    : dir_("dpba_fuzz"), names_(std::move(names)) {
  for (const std::string& name : names_) {
    std::filesystem::create_directories(
        std::filesystem::path(File(name)).parent_path());
  }
}

void FuzzFiles::Write(const uint8_t* data, size_t size) {
  for (const std::string& name : names_) std::filesystem::remove(File(name));
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const std::string_view marker = "--- ";
  size_t line = 0;
  std::ofstream* current = nullptr;
  std::ofstream file;
  while (line < text.size()) {
    size_t end = text.find('\n', line);
    end = end == std::string_view::npos ? text.size() : end + 1;
    const std::string_view row = text.substr(line, end - line);
    line = end;
    if (row.substr(0, marker.size()) == marker) {
      std::string name(row.substr(marker.size()));
      while (!name.empty() && (name.back() == '\n' || name.back() == '\r')) {
        name.pop_back();
      }
      file.close();
      current = nullptr;
      if (std::find(names_.begin(), names_.end(), name) != names_.end()) {
        file.open(File(name), std::ios::binary | std::ios::app);
        current = &file;
      }
      continue;
    }
    if (current != nullptr) current->write(row.data(), row.size());
  }
}

}  // namespace dpba::fuzz
