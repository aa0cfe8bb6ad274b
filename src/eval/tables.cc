#include "groundcal/tables.h"

#include <iomanip>
#include <sstream>
#include <utility>

#include "groundcal/error.h"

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
std::ofstream OpenForWriting(const std::string& path) {
  std::ofstream out(path);
  if (!out) throw Error("cannot write " + path);
  return out;
}
}  // namespace

CsvFile::CsvFile(const std::string& path, std::initializer_list<const char*> columns,
                 int significant_digits)
    : path_(path), out_(OpenForWriting(path)), writer_(out_, columns, significant_digits) {}

void CsvFile::EndRow() {
  try {
    writer_.EndRow();
  } catch (const Error& e) {
    throw Error(path_ + ": " + e.what());
  }
}

void CsvFile::Close() {
  if (!out_.is_open()) return;
  out_.close();
  if (!out_) throw Error("cannot write " + path_);
}

CsvFile::~CsvFile() {
  if (out_.is_open()) out_.close();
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
