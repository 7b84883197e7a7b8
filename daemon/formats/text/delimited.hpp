// Line and field splitting for the text table formats (TRC, CSV), with strict number parsing.
#pragma once

#include <string_view>
#include <vector>

namespace mvalign::text {

// Lines without their '\n' / "\r\n".
std::vector<std::string_view> split_lines(std::string_view text);
// Fields separated by `sep`; empty fields are kept (a missing value).
std::vector<std::string_view> split_fields(std::string_view line, char sep);
std::string_view trim(std::string_view s);
// A finite or NaN number occupying the whole (trimmed) field; false for anything else.
bool parse_double(std::string_view field, double* out);
// The first line not starting with '#' (a header row after comment lines); empty if none.
std::string_view header_row(std::string_view text);
// Guess between ',', ';' and '\t' from a header line.
char guess_separator(std::string_view header);

}  // namespace mvalign::text
