#include "granular/finite_output.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <sstream>
#include <vector>

namespace granular {
namespace {

std::vector<std::string> split(const std::string& line, char sep) {
    std::vector<std::string> out;
    std::string field;
    std::istringstream in(line);
    while (std::getline(in, field, sep)) out.push_back(field);
    if (!line.empty() && line.back() == sep) out.emplace_back();
    return out;
}

[[noreturn]] void fail(const std::string& file_name, const std::string& where,
                       const std::string& value) {
    throw NonFiniteOutput(file_name + " not written: " + where + " is " + value +
                          " (a non-finite result; the run failed)");
}

void walk(const std::string& file_name, const nlohmann::json& j, const std::string& path) {
    if (j.is_null()) fail(file_name, "'" + path + "'", "null (NaN or infinity)");
    if (j.is_number_float() && !std::isfinite(j.get<double>()))
        fail(file_name, "'" + path + "'", std::to_string(j.get<double>()));
    if (j.is_object())
        for (const auto& [key, value] : j.items())
            walk(file_name, value, path.empty() ? key : path + "." + key);
    if (j.is_array())
        for (std::size_t k = 0; k < j.size(); ++k)
            walk(file_name, j[k], path + "[" + std::to_string(k) + "]");
}

}  // namespace

void require_finite_csv(const std::string& file_name, const std::string& csv_text) {
    std::istringstream in(csv_text);
    std::string line;
    std::getline(in, line);
    const std::vector<std::string> header = split(line, ',');
    for (long row = 1; std::getline(in, line); ++row) {
        const std::vector<std::string> fields = split(line, ',');
        for (std::size_t k = 0; k < fields.size(); ++k) {
            const char* text = fields[k].c_str();
            char* end = nullptr;
            const double v = std::strtod(text, &end);
            const std::string column = k < header.size() ? header[k] : std::to_string(k + 1);
            const std::string where = "row " + std::to_string(row) + ", column " + column;
            if (end == text || *end != '\0') fail(file_name, where, "'" + fields[k] + "'");
            if (!std::isfinite(v)) fail(file_name, where, fields[k]);
        }
    }
}

void require_finite_json(const std::string& file_name, const std::string& json_text) {
    // allow_exceptions=false: a text that does not parse is as bad as a NaN.
    const nlohmann::json j = nlohmann::json::parse(json_text, nullptr, false);
    if (j.is_discarded()) fail(file_name, "the text", "not valid JSON");
    walk(file_name, j, "");
}

}  // namespace granular
