#include "file_bytes.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <fstream>
#include <system_error>

#include "reliefdf/runtime/error.h"

namespace reliefdf::detail {

std::string read_file_bytes(const std::filesystem::path& path, std::size_t max_bytes) {
    std::ifstream file;
    errno = 0;
    file.open(path, std::ios::in | std::ios::binary);
    if (!file)
        throw Error("cannot open " + quoted(path) + ": " +
                    (errno != 0 ? std::generic_category().message(errno) : std::string("open failed")));
    std::string bytes;
    std::array<char, 1 << 16> chunk{};
    while (bytes.size() < max_bytes) {
        const std::size_t want = std::min(chunk.size(), max_bytes - bytes.size());
        file.read(chunk.data(), static_cast<std::streamsize>(want));
        if (file.gcount() <= 0) break;
        bytes.append(chunk.data(), static_cast<std::size_t>(file.gcount()));
    }
    if (file.bad()) throw Error("cannot read " + quoted(path) + ": read error");
    return bytes;
}

}  // namespace reliefdf::detail
