#include "groundcal/tables.h"

#include <unistd.h>

#include <filesystem>
#include <iomanip>
#include <sstream>
#include <utility>

#include "groundcal/error.h"
#include "groundcal/output_file.h"

namespace groundcal {

std::string Fixed(double value, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << value;
  return s.str();
}

std::string Significant(double value, int digits) {
  std::ostringstream s;
  s << std::setprecision(digits) << value;
  return s.str();
}

std::string AlignLeft(const std::string& text, std::size_t width) {
  return text.size() >= width ? text : text + std::string(width - text.size(), ' ');
}

std::string AlignRight(const std::string& text, std::size_t width) {
  return text.size() >= width ? text : std::string(width - text.size(), ' ') + text;
}

CsvWriter::CsvWriter(std::ostream& out, std::initializer_list<const char*> columns,
                     int significant_digits)
    : out_(out), significant_digits_(significant_digits), columns_(columns.size()) {
  for (const char* c : columns) *this << c;
  EndRow();
}

CsvWriter& CsvWriter::operator<<(const std::string& field) {
  if (fields_ > 0) out_ << ',';
  out_ << field;
  ++fields_;
  return *this;
}

CsvWriter& CsvWriter::operator<<(double value) {
  return *this << Significant(value, significant_digits_);
}

CsvWriter& CsvWriter::operator<<(int value) { return *this << std::to_string(value); }

CsvWriter& CsvWriter::operator<<(long long value) { return *this << std::to_string(value); }

void CsvWriter::EndRow() {
  if (fields_ != columns_) {
    throw Error("a row of " + std::to_string(fields_) + " fields, the header has " +
                std::to_string(columns_));
  }
  out_ << '\n';
  fields_ = 0;
}

namespace {
// The folder that will hold `path` exists and may be written (checked up front, so that a run
// does not compute a table it cannot write).
const std::string& CheckWritable(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  const std::string folder = parent.empty() ? "." : parent.string();
  if (::access(folder.c_str(), W_OK | X_OK) != 0) throw Error("cannot write " + path);
  return path;
}
}  // namespace

CsvFile::CsvFile(const std::string& path, std::initializer_list<const char*> columns,
                 int significant_digits)
    : path_(CheckWritable(path)), writer_(out_, columns, significant_digits) {}

void CsvFile::EndRow() {
  try {
    writer_.EndRow();
  } catch (const Error& e) {
    throw Error(path_ + ": " + e.what());
  }
}

void CsvFile::Close() {
  if (closed_) return;
  closed_ = true;
  WriteFileAtomically(path_, out_.str());
}

MarkdownTable::MarkdownTable(std::vector<std::string> header) : header_(std::move(header)) {}

void MarkdownTable::AddRow(std::vector<std::string> cells) { rows_.push_back(std::move(cells)); }

std::string MarkdownTable::str() const {
  std::ostringstream s;
  const auto row = [&](const std::vector<std::string>& cells) {
    s << '|';
    for (const std::string& c : cells) s << ' ' << c << " |";
    s << '\n';
  };
  row(header_);
  s << '|';
  for (std::size_t i = 0; i < header_.size(); ++i) s << "---|";
  s << '\n';
  for (const auto& r : rows_) row(r);
  return s.str();
}

}  // namespace groundcal
