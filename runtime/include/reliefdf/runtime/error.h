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

/// `text` with each control character (U+0000 to U+001F, U+007F) written as an escape: \n, \r, \t
/// or \xHH. A file name or a file's stored text reaches the terminal only through this, so that it
/// can neither break a one-line message nor send escape sequences.
std::string printable(std::string_view text);
/// "'<path>'", the way every message names a file (printable).
std::string quoted(const std::filesystem::path& path);
/// `text` with line breaks turned into spaces, other control characters escaped (printable) and
/// trailing whitespace dropped: library messages can span lines, reliefdf::Error messages may not.
std::string one_line(std::string_view text);

}  // namespace reliefdf
