// What the fuzz harnesses share (tests/fuzz/README.md). A file reader's
// input is several files in one: each starts with a line "--- NAME", NAME
// one of the harness's file names, and holds the lines up to the next such
// line. The files an input leaves out are absent, so that a missing file is
// fuzzed too.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include "common/util/error.h"
#include "tests/support/temp_dir.h"

namespace dpba::fuzz {

class FuzzFiles {
 public:
  // `names` may contain '/'; their folders are made once.
  explicit FuzzFiles(std::vector<std::string> names);

  // Writes the sections of `data` to their files and removes the others.
  void Write(const uint8_t* data, size_t size);

  std::string File(const std::string& name) const { return dir_.File(name); }
  std::string directory() const { return dir_.path().string(); }

 private:
  test_support::ScopedTempDir dir_;
  std::vector<std::string> names_;
};

// Runs `read`: an InputError (bad input named by file, line and field) is
// the expected answer to a bad input; any other exception is a finding, so
// the harness aborts with it.
template <class Read>
void ExpectOnlyInputError(const Read& read) {
  try {
    read();
  } catch (const InputError&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "not an InputError: %s\n", e.what());
    std::abort();
  }
}

}  // namespace dpba::fuzz
