#pragma once
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

namespace reliefdf {

/// Every failure reliefdf reports to a user: the message is one line, ready to print after "error: ".
class Error : public std::runtime_error {
public:
    explicit Error(const std::string& message) : std::runtime_error(message) {}
};

/// "'<path>'", the way every message names a file.
std::string quoted(const std::filesystem::path& path);
/// `text` with line breaks turned into spaces and trailing whitespace dropped: library messages can
/// span lines, reliefdf::Error messages may not.
std::string one_line(std::string_view text);

}  // namespace reliefdf
