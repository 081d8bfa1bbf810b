#include "reliefdf/runtime/error.h"

#include <algorithm>

namespace reliefdf {

std::string quoted(const std::filesystem::path& path) {
    std::string text = "'";  // not "'" + path.string(): GCC 12 warns falsely on it (-Wrestrict, PR 105651)
    text += path.string();
    return text + "'";
}

std::string one_line(std::string_view text) {
    std::string line(text);
    std::ranges::replace_if(line, [](char c) { return c == '\n' || c == '\r'; }, ' ');
    line.erase(line.find_last_not_of(" \t") + 1);
    return line;
}

}  // namespace reliefdf
