// CSV fields (RFC 4180): a field with a comma, quote or line break is quoted, quotes doubled.
#pragma once

#include <charconv>
#include <string>
#include <string_view>

namespace lambert {

inline std::string csv_field(std::string_view s) {
    if (s.find_first_of(",\"\r\n") == std::string_view::npos) return std::string(s);
    std::string out = "\"";
    for (char ch : s) {
        if (ch == '"') out += '"';
        out += ch;
    }
    return out + "\"";
}

/// x in the shortest form that reads back as the same double (std::to_chars): 0.7, not
/// 0.69999999999999996, yet every digit a reader needs for the bits.
inline std::string csv_number(double x) {
    char text[32];
    const auto end = std::to_chars(text, text + sizeof text, x).ptr;
    return std::string(text, end);
}

}  // namespace lambert
