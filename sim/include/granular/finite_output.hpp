#pragma once
// No NaN or infinity ever leaves the simulator: every output file is rendered
// in memory and checked with these functions before a byte is written.
#include <stdexcept>
#include <string>

namespace granular {

// Thrown when a rendered output holds a non-finite number; the message is
// one line naming the file, the place and the value.
struct NonFiniteOutput : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// CSV with a header row: every other field must parse as a finite number.
void require_finite_csv(const std::string& file_name, const std::string& csv_text);

// JSON as written by nlohmann::json, which renders NaN and infinities as
// null: the simulator writes no null of its own, so a null is a non-finite
// number (and so is a literal NaN/Infinity, should another writer be used).
void require_finite_json(const std::string& file_name, const std::string& json_text);

}  // namespace granular
