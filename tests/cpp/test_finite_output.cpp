// The check that keeps NaN and infinity out of every output file.
#include "granular/finite_output.hpp"

#include <gtest/gtest.h>

using granular::NonFiniteOutput;
using granular::require_finite_csv;
using granular::require_finite_json;

namespace {
// The message of the NonFiniteOutput that `check` throws for `text`, or "".
template <class Check>
std::string error_of(Check check, const std::string& file_name, const std::string& text) {
    try {
        check(file_name, text);
    } catch (const NonFiniteOutput& e) {
        return e.what();
    }
    return "";
}
std::string csv_error(const std::string& text) {
    return error_of(require_finite_csv, "profile.csv", text);
}
std::string json_error(const std::string& text) {
    return error_of(require_finite_json, "summary.json", text);
}
}  // namespace

TEST(FiniteOutput, CsvNamesTheRowAndColumnOfANonFiniteValue) {
    EXPECT_EQ(csv_error("y,vx\n0.5,1e-3\n1.5,-2\n"), "");
    EXPECT_NE(csv_error("y,vx\n0.5,1\n1.5,nan\n").find("row 2, column vx is nan"),
              std::string::npos);
    EXPECT_NE(csv_error("y,vx\n-inf,1\n").find("row 1, column y is -inf"), std::string::npos);
    EXPECT_NE(csv_error("y,vx\n1,\n").find("column vx is ''"), std::string::npos);
    EXPECT_NE(csv_error("y,vx\n1,2x\n").find("'2x'"), std::string::npos);
    EXPECT_EQ(csv_error("y,vx\n1,nan\n").find('\n'), std::string::npos);  // one line
}

TEST(FiniteOutput, JsonNullIsANonFiniteNumber) {
    EXPECT_EQ(json_error(R"({"phi": {"mean": 0.6, "err": 1e-3}, "box": [1, 2, 3], "s": "x"})"),
              "");
    EXPECT_NE(json_error(R"({"phi": {"mean": null, "err": 1e-3}})").find("'phi.mean'"),
              std::string::npos);
    EXPECT_NE(json_error(R"({"box": [1, null, 3]})").find("'box[1]'"), std::string::npos);
    EXPECT_NE(json_error(R"({"phi": NaN})").find("not valid JSON"), std::string::npos);
}
