#pragma once
#include <stdexcept>
#include <string>

namespace reliefdf {

/// Every failure reliefdf reports to a user: the message is one line, ready to print after "error: ".
class Error : public std::runtime_error {
public:
    explicit Error(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace reliefdf
