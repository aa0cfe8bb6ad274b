// The number formats and table writers of every report groundcal writes: the command line's
// `evaluate` and `compare`, and the benchmarks' CSV and Markdown files. One copy, so that a
// number is written the same way wherever it appears.
#pragma once

#include <cstddef>
#include <initializer_list>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

namespace groundcal {

// `value` with `digits` decimals (std::fixed): Fixed(0.12345, 3) is "0.123".
std::string Fixed(double value, int digits);
// `value` with `digits` significant digits (the stream's general format): Significant(1234.5, 3)
// is "1.23e+03", Significant(0.5, 3) is "0.5".
std::string Significant(double value, int digits);

// `text` padded with spaces to `width` characters, on the right (AlignLeft) or on the left
// (AlignRight); longer text is kept whole, as std::setw does.
std::string AlignLeft(const std::string& text, std::size_t width);
std::string AlignRight(const std::string& text, std::size_t width);

// A CSV table written row by row to a stream: a header, then rows of exactly as many fields.
// Numbers with `significant_digits` significant digits (10 by default), the same for the same
// values on every run. Fields are written as they are (no quoting): groundcal's fields hold no
// commas.
class CsvWriter {
 public:
  // Writes the header row.
  CsvWriter(std::ostream& out, std::initializer_list<const char*> columns,
            int significant_digits = 10);
  CsvWriter& operator<<(const std::string& field);
  CsvWriter& operator<<(const char* field) { return *this << std::string(field); }
  CsvWriter& operator<<(double value);
  CsvWriter& operator<<(int value);
  CsvWriter& operator<<(long long value);
  // Ends the row; throws Error when it has not as many fields as the header.
  void EndRow();

 private:
  std::ostream& out_;
  int significant_digits_;
  std::size_t columns_ = 0;
  std::size_t fields_ = 0;  // in the current row
};

// A CsvWriter on a file of its own, written whole by Close() (WriteFileAtomically: the file holds
// its previous contents until then, and never a part of the table). The constructor throws
// Error "cannot write PATH" when the file's folder does not exist or cannot be written; Close()
// throws Error "PATH: cannot write: REASON". Destroyed without Close() (an exception ended the
// run), nothing is written.
class CsvFile {
 public:
  CsvFile(const std::string& path, std::initializer_list<const char*> columns,
          int significant_digits = 10);
  template <typename T>
  CsvFile& operator<<(const T& field) {
    writer_ << field;
    return *this;
  }
  void EndRow();  // as CsvWriter's, the message naming the file
  // Writes the file (once; later calls do nothing).
  void Close();

 private:
  std::string path_;
  std::ostringstream out_;
  CsvWriter writer_;
  bool closed_ = false;
};

// A Markdown table: a header row and rows of already formatted cells.
//   | a | b |
//   |---|---|
//   | 1 | 2 |
class MarkdownTable {
 public:
  explicit MarkdownTable(std::vector<std::string> header);
  void AddRow(std::vector<std::string> cells);
  std::string str() const;

 private:
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;
};

}  // namespace groundcal
