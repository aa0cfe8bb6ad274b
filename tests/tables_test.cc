// Tests of the number formats and table writers (groundcal/tables.h) that the command line and
// the benchmarks share.
#include "groundcal/tables.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>

#include "groundcal/error.h"

namespace groundcal {
namespace {

TEST(Fixed, GivesTheDecimalsAsked) {
  EXPECT_EQ(Fixed(0.12345, 3), "0.123");
  EXPECT_EQ(Fixed(0.1236, 3), "0.124");
  EXPECT_EQ(Fixed(-2.5, 1), "-2.5");
  EXPECT_EQ(Fixed(12.0, 0), "12");
  EXPECT_EQ(Fixed(0.03, 5), "0.03000");
  EXPECT_EQ(Fixed(1234567.0, 2), "1234567.00");  // never switches to exponents
}

TEST(Significant, GivesTheDigitsAskedInTheGeneralFormat) {
  EXPECT_EQ(Significant(0.5, 3), "0.5");
  EXPECT_EQ(Significant(1234.5, 3), "1.23e+03");
  EXPECT_EQ(Significant(0.1 + 0.2, 10), "0.3");
  EXPECT_EQ(Significant(0.1 + 0.2, 17), "0.30000000000000004");
  EXPECT_EQ(Significant(-1e-7, 2), "-1e-07");
  EXPECT_EQ(Significant(std::nan(""), 10), "nan");
}

TEST(Align, PadsToTheWidthAndKeepsLongerTextWhole) {
  EXPECT_EQ(AlignLeft("ab", 5), "ab   ");
  EXPECT_EQ(AlignRight("ab", 5), "   ab");
  EXPECT_EQ(AlignLeft("abcdef", 3), "abcdef");
  EXPECT_EQ(AlignRight("abcdef", 3), "abcdef");
  EXPECT_EQ(AlignRight("", 2), "  ");
}

TEST(CsvWriter, WritesTheHeaderAndRowsWithTenSignificantDigits) {
  std::ostringstream out;
  CsvWriter csv(out, {"name", "value", "count", "big"});
  csv << "a" << 0.1 + 0.2 << 3 << 1234567890123LL;
  csv.EndRow();
  csv << std::string("b") << 1.0 / 3.0 << -1 << 0LL;
  csv.EndRow();
  csv << "" << std::numeric_limits<double>::quiet_NaN() << 0 << 0LL;
  csv.EndRow();
  EXPECT_EQ(out.str(),
            "name,value,count,big\n"
            "a,0.3,3,1234567890123\n"
            "b,0.3333333333,-1,0\n"
            ",nan,0,0\n");
}

TEST(CsvWriter, TakesOtherPrecisions) {
  std::ostringstream out;
  CsvWriter csv(out, {"t"}, 6);
  csv << 1.0 / 3.0;
  csv.EndRow();
  EXPECT_EQ(out.str(), "t\n0.333333\n");
}

TEST(CsvWriter, RefusesARowOfTheWrongLength) {
  std::ostringstream out;
  CsvWriter csv(out, {"a", "b"});
  csv << 1;
  try {
    csv.EndRow();
    FAIL() << "a short row was taken";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "a row of 1 fields, the header has 2");
  }
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(CsvFile, WritesTheFileAndNamesItInErrors) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "groundcal_tables_test.csv").string();
  {
    CsvFile csv(path, {"x", "y"});
    csv << 2.5 << "z";
    csv.EndRow();
    csv << 1;
    try {
      csv.EndRow();
      FAIL() << "a short row was taken";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()), path + ": a row of 1 fields, the header has 2");
    }
    csv.Close();
  }
  EXPECT_EQ(ReadAll(path), "x,y\n2.5,z\n1");
  std::filesystem::remove(path);
}

// The table replaces the file whole at Close(); a run that ends before (an exception) leaves the
// previous file as it was.
TEST(CsvFile, ReplacesTheFileOnlyWhenClosed) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "groundcal_tables_test_atomic.csv").string();
  {
    CsvFile csv(path, {"a"});
    csv << 1;
    csv.EndRow();
    csv.Close();
  }
  try {
    CsvFile csv(path, {"a"});
    csv << 2;
    csv.EndRow();
    EXPECT_EQ(ReadAll(path), "a\n1\n") << "the file changed before Close()";
    throw Error("the run failed");
  } catch (const Error&) {
  }
  EXPECT_EQ(ReadAll(path), "a\n1\n");
  {
    CsvFile csv(path, {"a"});
    csv << 3;
    csv.EndRow();
    csv.Close();
    csv.Close();  // once
  }
  EXPECT_EQ(ReadAll(path), "a\n3\n");
  std::filesystem::remove(path);
}

TEST(CsvFile, ThrowsWhenTheFileCannotBeWritten) {
  try {
    CsvFile csv("/nonexistent-folder/x.csv", {"a"});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "cannot write /nonexistent-folder/x.csv");
  }
}

TEST(MarkdownTable, WritesAHeaderARuleAndTheRows) {
  MarkdownTable table({"method", "σ (px)"});
  table.AddRow({"closed_form", "0.5"});
  table.AddRow({"refined", ""});
  EXPECT_EQ(table.str(),
            "| method | σ (px) |\n"
            "|---|---|\n"
            "| closed_form | 0.5 |\n"
            "| refined |  |\n");
  EXPECT_EQ(MarkdownTable({"a"}).str(), "| a |\n|---|\n");
}

}  // namespace
}  // namespace groundcal
