#include "common/util/file_util.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <iterator>
#include <system_error>

#include "common/util/error.h"

namespace dpba {
namespace {

namespace fs = std::filesystem;

bool IsBlank(char c) { return c == ' ' || c == '\t'; }

// Sets fields[index] to [begin, end), reusing the string already there.
void SetField(size_t index, const char* begin, const char* end,
              std::vector<std::string>* fields) {
  if (index < fields->size()) {
    (*fields)[index].assign(begin, end);
  } else {
    fields->emplace_back(begin, end);
  }
}

// Splits [begin, end) into `fields` as TextRowReader describes.
void SplitFields(const char* begin, const char* end, char delimiter,
                 std::vector<std::string>* fields) {
  size_t count = 0;
  if (delimiter == ' ') {
    const auto is_space = [](char c) {
      return std::isspace(static_cast<unsigned char>(c)) != 0;
    };
    for (const char* field = std::find_if_not(begin, end, is_space);
         field != end;) {
      const char* field_end = std::find_if(field, end, is_space);
      SetField(count++, field, field_end, fields);
      field = std::find_if_not(field_end, end, is_space);
    }
  } else {
    for (const char* field = begin;;) {
      const char* field_end = std::find(field, end, delimiter);
      const char* first = std::find_if_not(field, field_end, IsBlank);
      const char* last = field_end;
      while (last != first && IsBlank(last[-1])) --last;
      SetField(count++, first, last, fields);
      if (field_end == end) break;
      field = field_end + 1;
    }
  }
  fields->resize(count);
}

}  // namespace

void WriteFileAtomic(const std::string& path, const std::string& content) {
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty()) CreateDirectories(parent.string());
  std::string temp_path;
  int fd = -1;
  do {
    temp_path = FreshSiblingPath(path, "tmp");
    fd = open(temp_path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  } while (fd < 0 && errno == EEXIST);
  if (fd < 0) {
    ThrowInputError(
        path, 0, "",
        std::string("cannot create a temporary file: ") + std::strerror(errno));
  }
  int error = 0;
  for (size_t written = 0; written < content.size() && error == 0;) {
    const ssize_t n =
        write(fd, content.data() + written, content.size() - written);
    if (n >= 0) {
      written += static_cast<size_t>(n);
    } else if (errno != EINTR) {
      error = errno;
    }
  }
  if (error == 0 && fsync(fd) != 0) error = errno;
  if (close(fd) != 0 && error == 0) error = errno;
  if (error == 0 && std::rename(temp_path.c_str(), path.c_str()) != 0) {
    error = errno;
  }
  if (error != 0) {
    unlink(temp_path.c_str());
    ThrowInputError(path, 0, "",
                    std::string("cannot write: ") + std::strerror(error));
  }
}

bool IsRegularFile(const std::string& path) {
  std::error_code error;
  return fs::is_regular_file(path, error);
}

bool PathExists(const std::string& path) {
  std::error_code error;
  return fs::exists(path, error);
}

std::string ReadFileBytes(const std::string& path) {
  if (!IsRegularFile(path)) {
    ThrowInputError(path, 0, "", "file does not exist");
  }
  std::ifstream file(path, std::ios::binary);
  std::string bytes;
  if (file) bytes.assign(std::istreambuf_iterator<char>(file), {});
  if (!file && !file.eof()) ThrowInputError(path, 0, "", "cannot read file");
  return bytes;
}

void CreateDirectories(const std::string& path) {
  std::error_code error;
  fs::create_directories(path, error);
  if (error) {
    ThrowInputError(path, 0, "", "cannot create directory: " + error.message());
  }
}

std::string FreshSiblingPath(const std::string& path, const std::string& tag) {
  static std::atomic<unsigned> counter{0};
  while (true) {
    std::string candidate = path + "." + tag + "-" + std::to_string(getpid()) +
                            "-" + std::to_string(counter++);
    if (!fs::exists(candidate)) return candidate;
  }
}

namespace {

void RenameOrThrow(const fs::path& from, const fs::path& to) {
  std::error_code error;
  fs::rename(from, to, error);
  if (error) {
    ThrowInputError(
        to.string(), 0, "",
        "cannot rename '" + from.string() + "' to it: " + error.message());
  }
}

}  // namespace

void MoveIntoPlace(const std::string& from, const std::string& to) {
  if (!fs::is_directory(to)) {
    RenameOrThrow(from, to);
    return;
  }
  const fs::path old = FreshSiblingPath(to, "old");
  RenameOrThrow(to, old);
  try {
    RenameOrThrow(from, to);
  } catch (...) {
    std::error_code ignored;  // the old one is back unless this fails too
    fs::rename(old, to, ignored);
    throw;
  }
  std::error_code ignored;  // the new one is in place either way
  fs::remove_all(old, ignored);
}

TextRowReader::TextRowReader(const std::string& path, char delimiter,
                             char comment)
    : path_(path),
      file_(path, std::ios::binary),
      delimiter_(delimiter),
      comment_(comment) {
  if (!file_) ThrowInputError(path, 0, "", "cannot open file");
}

bool TextRowReader::Next(TextRow* row) {
  while (std::getline(file_, line_)) {
    ++line_number_;
    if (!line_.empty() && line_.back() == '\r') line_.pop_back();
    const size_t first = line_.find_first_not_of(" \t");
    if (first == std::string::npos ||
        (comment_ != '\0' && line_[first] == comment_)) {
      continue;
    }
    row->line = line_number_;
    SplitFields(line_.data(), line_.data() + line_.size(), delimiter_,
                &row->fields);
    return true;
  }
  if (file_.bad()) ThrowInputError(path_, 0, "", "read error");
  return false;
}

std::vector<TextRow> ReadTextRows(const std::string& path, char delimiter,
                                  char comment) {
  TextRowReader reader(path, delimiter, comment);
  std::vector<TextRow> rows;
  for (TextRow row; reader.Next(&row);) rows.push_back(row);
  return rows;
}

RowParser::RowParser(const std::string& file, const TextRow& row,
                     const std::vector<std::string>& columns,
                     size_t num_required)
    : file_(file), row_(row), columns_(columns) {
  const size_t n = row.fields.size();
  if (n > columns.size()) {
    Fail("column " + std::to_string(columns.size() + 1),
         "extra field; expected " + std::to_string(columns.size()) +
             " fields, got " + std::to_string(n));
  }
  if (n < columns.size() && n != num_required) {
    Fail(n, "missing; expected " + std::to_string(columns.size()) +
                " fields, got " + std::to_string(n));
  }
}

double RowParser::Double(size_t col) const {
  const std::string& text = row_.fields[col];
  double value = 0.0;
  const std::from_chars_result result =
      std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || result.ec != std::errc() ||
      result.ptr != text.data() + text.size()) {
    Fail(col, "expected a number, got '" + text + "'");
  }
  if (!std::isfinite(value)) Fail(col, "must be finite, got '" + text + "'");
  return value;
}

int64_t RowParser::Id(size_t col) const {
  const std::string& text = row_.fields[col];
  int64_t value = 0;
  const std::from_chars_result result =
      std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || result.ec != std::errc() ||
      result.ptr != text.data() + text.size() || value < 0) {
    Fail(col, "expected a non-negative integer, got '" + text + "'");
  }
  return value;
}

void RowParser::Fail(size_t col, const std::string& message) const {
  Fail(columns_[col], message);
}

void RowParser::Fail(const std::string& field,
                     const std::string& message) const {
  ThrowInputError(file_, row_.line, field, message);
}

// Without a precision, std::to_chars gives the shortest text that reads back
// exactly. 400 characters hold even a fixed-format DBL_MAX (309 digits).
// Adding +0.0 turns -0 into +0 and leaves every other value alone.
std::string FormatDouble(double value) {
  char buffer[400];
  return std::string(
      buffer, std::to_chars(buffer, buffer + sizeof(buffer), value + 0.0).ptr);
}

std::string FormatFixed(double value) {
  char buffer[400];
  const std::to_chars_result result = std::to_chars(
      buffer, buffer + sizeof(buffer), value + 0.0, std::chars_format::fixed);
  return std::string(buffer, result.ptr);
}

}  // namespace dpba
