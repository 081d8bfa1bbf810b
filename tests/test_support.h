#pragma once
// Helpers more than one test file needs: reading and writing files, temporary directories. The test
// maps are in test_maps.h.

#include <gtest/gtest.h>
#include <stdlib.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>

namespace reliefdf::test {

// ---------------------------------------------------------------------------------------------------
// Files and directories

/// The whole file, byte for byte ("" if it cannot be read).
inline std::string read_bytes(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Creates or truncates `path` and writes exactly `bytes` to it.
inline void write_bytes(const std::filesystem::path& path, const std::string& bytes) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), std::streamsize(bytes.size()));
    out.close();
    if (!out) ADD_FAILURE() << "cannot write " << path;
}

/// A fresh, empty directory under the system's temporary directory, removed with everything in it
/// when this goes out of scope, entries a test made read-only (or unreadable) included.
class TempDir {
public:
    explicit TempDir(const std::string& prefix = "reliefdf-test") {
        std::string templ = (std::filesystem::temp_directory_path() / (prefix + "-XXXXXX")).string();
        if (::mkdtemp(templ.data()) == nullptr)
            throw std::runtime_error("cannot create a temporary directory " + templ + ": " + std::strerror(errno));
        path_ = templ;
    }
    ~TempDir() {
        namespace fs = std::filesystem;
        std::error_code ec;
        // Give the owner access back so that everything can go.
        for (auto it = fs::recursive_directory_iterator(path_, ec); !ec && it != fs::recursive_directory_iterator();
             it.increment(ec))
            if (!it->is_symlink()) fs::permissions(it->path(), fs::perms::owner_all, fs::perm_options::add, ec);
        fs::permissions(path_, fs::perms::owner_all, fs::perm_options::add, ec);
        fs::remove_all(path_, ec);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;

    const std::filesystem::path& path() const { return path_; }

private:
    std::filesystem::path path_;
};

}  // namespace reliefdf::test
