#include "file_identity.h"

#include <sys/stat.h>

#include <system_error>

namespace reliefdf::cli {

FileIdentity file_identity(const std::filesystem::path& path) {
    struct stat info {};
    if (::stat(path.c_str(), &info) == 0) return std::pair{info.st_dev, info.st_ino};
    std::error_code ec;
    std::filesystem::path resolved = std::filesystem::weakly_canonical(std::filesystem::absolute(path, ec), ec);
    if (ec) resolved = std::filesystem::absolute(path, ec).lexically_normal();
    return resolved;
}

}  // namespace reliefdf::cli
