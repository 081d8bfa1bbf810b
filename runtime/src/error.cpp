#include "reliefdf/runtime/error.h"

#include <algorithm>

namespace reliefdf {

std::string printable(std::string_view text) {
    std::string out;
    out.reserve(text.size());
    for (const char c : text) {
        const auto byte = static_cast<unsigned char>(c);
        if (byte >= 0x20 && byte != 0x7f) out += c;
        else if (c == '\n')
            out += "\\n";
        else if (c == '\r')
            out += "\\r";
        else if (c == '\t')
            out += "\\t";
        else {
            constexpr char kHex[] = "0123456789abcdef";
            out += "\\x";
            out += kHex[byte >> 4];
            out += kHex[byte & 0xf];
        }
    }
    return out;
}

std::string quoted(const std::filesystem::path& path) {
    std::string text = "'";  // not "'" + path.string(): GCC 12 warns falsely on it (-Wrestrict, PR 105651)
    text += printable(path.string());
    return text + "'";
}

std::string one_line(std::string_view text) {
    std::string line(text);
    std::ranges::replace_if(
        line, [](char c) { return c == '\n' || c == '\r' || c == '\t'; }, ' ');
    line = printable(line);
    line.erase(line.find_last_not_of(" \t") + 1);
    return line;
}

}  // namespace reliefdf
