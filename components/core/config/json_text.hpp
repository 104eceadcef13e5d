#pragma once
// The two JSON scalars every results file writes (summary.json, <component>.json): one
// implementation, so escaping and number format agree everywhere.

#include <string>

namespace pgpc {

/// A quoted JSON string: quotes and backslashes escaped, control characters as \uXXXX.
std::string json_string(const std::string& s);
/// %.10g, or null for a non-finite value (JSON has no NaN).
std::string json_number(double v);

}  // namespace pgpc
