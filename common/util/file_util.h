// Atomic file output (nothing already written is lost if a run dies), and
// the delimited-text reading and exact number formatting shared by the map
// and trajectory readers and writers.
#pragma once

#include <cstddef>
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

namespace dpba {

// Writes `content` to `path` via a temporary file in the same directory and
// rename(2). Creates missing parent directories. Throws InputError naming
// the path on failure.
void WriteFileAtomic(const std::string& path, const std::string& content);

// The whole content of the file `path`; throws InputError naming the path
// when it is missing or cannot be read.
std::string ReadFileBytes(const std::string& path);

// Whether `path` names a regular file, or anything; false also when it
// cannot be examined (a name too long, no permission), so that a path read
// from a file never throws std::filesystem's errors.
bool IsRegularFile(const std::string& path);
bool PathExists(const std::string& path);

// Creates a directory and its parents; throws InputError naming the path.
void CreateDirectories(const std::string& path);

// A path next to `path` that does not exist yet: path.<tag>-<pid>-<n>.
// Create it exclusively (O_EXCL, mkdir) and retry if that finds it taken.
std::string FreshSiblingPath(const std::string& path, const std::string& tag);

// Moves the file or directory `from` to `to`, replacing what is there: a
// file by rename(2); a directory by renaming the old one aside, moving the
// new one in and only then removing the old one (restored if the move
// fails). Throws InputError naming the paths.
void MoveIntoPlace(const std::string& from, const std::string& to);

// One line of a delimited text file, split into fields.
struct TextRow {
  int line = 0;  // 1-based
  std::vector<std::string> fields;
};

// Reads `path` one row at a time, split at each `delimiter`, or at runs of
// whitespace when `delimiter` is ' '. A trailing '\r' and the spaces and
// tabs around each field are dropped. Blank lines, and lines that start with
// `comment` when it is not '\0', are skipped. There is no quoting. Only the
// current line is held.
class TextRowReader {
 public:
  // Throws InputError when `path` cannot be opened.
  TextRowReader(const std::string& path, char delimiter, char comment);

  // Reads the next row into `row`, reusing the storage of its fields.
  // Returns false at the end of the file; throws InputError on a read error.
  bool Next(TextRow* row);

 private:
  std::string path_;
  std::ifstream file_;
  char delimiter_;
  char comment_;
  int line_number_ = 0;
  std::string line_;
};

// All rows of `path`, as TextRowReader reads them.
std::vector<TextRow> ReadTextRows(const std::string& path, char delimiter,
                                  char comment);

// Typed access to the fields of one row. Every error is an InputError
// naming the file, the line and the column.
class RowParser {
 public:
  // The row must have columns.size() fields, or exactly `num_required` when
  // the remaining columns are left out. The arguments must outlive *this.
  RowParser(const std::string& file, const TextRow& row,
            const std::vector<std::string>& columns, size_t num_required);

  int line() const { return row_.line; }
  size_t size() const { return row_.fields.size(); }
  bool IsEmpty(size_t col) const { return row_.fields[col].empty(); }
  const std::string& Text(size_t col) const { return row_.fields[col]; }
  // A finite floating-point number.
  double Double(size_t col) const;
  // A non-negative decimal integer.
  int64_t Id(size_t col) const;

  [[noreturn]] void Fail(size_t col, const std::string& message) const;
  [[noreturn]] void Fail(const std::string& field,
                         const std::string& message) const;

 private:
  const std::string& file_;
  const TextRow& row_;
  const std::vector<std::string>& columns_;
};

// The shortest text that reads back as exactly `value` ("0.1", "1e-20");
// negative zero is written as 0.
std::string FormatDouble(double value);
// As FormatDouble, but never in exponent notation (for timestamps).
std::string FormatFixed(double value);

}  // namespace dpba
