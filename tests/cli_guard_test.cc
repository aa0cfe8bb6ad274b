// The command line's last catch (tools/groundcal/guard.h), which main.cc puts around every verb:
// a verb made to throw std::out_of_range, std::bad_alloc or something that is not a
// std::exception exits 3 with "groundcal VERB: internal error: ..." (never std::terminate); a
// groundcal::Error exits 2 with its message; otherwise the verb's own exit code.
#include <gtest/gtest.h>

#include <new>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "../tools/groundcal/guard.h"
#include "groundcal/error.h"

namespace groundcal::cli {
namespace {

const std::vector<std::string> kVerbs = {"simulate", "solve", "refine", "compare", "evaluate"};

TEST(RunGuarded, AnExceptionThatIsNotAGroundcalErrorIsAnInternalError) {
  for (const std::string& verb : kVerbs) {
    std::ostringstream err;
    const int code = RunGuarded(
        verb,
        []() -> int {
          const std::vector<int> empty;
          return empty.at(3);  // std::out_of_range
        },
        err);
    EXPECT_EQ(code, 3) << verb;
    EXPECT_EQ(err.str().rfind("groundcal " + verb + ": internal error: ", 0), 0u) << err.str();
    EXPECT_NE(err.str().find("vector"), std::string::npos)
        << "the exception's what(): " << err.str();
  }
}

TEST(RunGuarded, OutOfMemoryIsAnInternalError) {
  std::ostringstream err;
  EXPECT_EQ(RunGuarded(
                "solve", []() -> int { throw std::bad_alloc(); }, err),
            3);
  EXPECT_EQ(err.str().rfind("groundcal solve: internal error: out of memory", 0), 0u) << err.str();
}

TEST(RunGuarded, AnythingThrownIsCaught) {
  std::ostringstream err;
  EXPECT_EQ(RunGuarded(
                "refine", []() -> int { throw 42; }, err),
            3);
  EXPECT_EQ(err.str(),
            "groundcal refine: internal error: an exception that is not a std::exception\n");
}

TEST(RunGuarded, AGroundcalErrorIsBadInput) {
  for (const std::string& verb : kVerbs) {
    std::ostringstream err;
    EXPECT_EQ(RunGuarded(
                  verb, []() -> int { throw InputError("--dataset is required"); }, err),
              2);
    EXPECT_EQ(err.str(), "groundcal " + verb + ": --dataset is required\n");
    std::ostringstream err2;
    EXPECT_EQ(RunGuarded(
                  verb, []() -> int { throw DegenerateError("parallel lines"); }, err2),
              2);
  }
}

TEST(RunGuarded, TheVerbsExitCodeOtherwise) {
  std::ostringstream err;
  for (const int code : {0, 1, 2}) {
    EXPECT_EQ(RunGuarded(
                  "solve", [code] { return code; }, err),
              code);
  }
  EXPECT_EQ(err.str(), "");
  EXPECT_EQ(RunGuarded(
                "", []() -> int { throw std::logic_error("x"); }, err),
            3);
  EXPECT_EQ(err.str(), "groundcal: internal error: x\n");
}

}  // namespace
}  // namespace groundcal::cli
