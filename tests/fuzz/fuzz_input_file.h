#pragma once
// The fuzz input as a file: reliefdf's readers take paths (they check the file type and extension
// first), so each input is written to one per-process file that the next input overwrites.

#include <unistd.h>

#include <cstddef>
#include <cstdio>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

namespace reliefdf::fuzz {

/// Writes `size` bytes to <tmp>/reliefdf-fuzz-<pid>/input<extension> and returns that path.
inline std::filesystem::path write_input_file(const std::uint8_t* data, std::size_t size, const std::string& extension) {
    static const std::filesystem::path dir = [] {
        // The pid in ten digits: a path of one length in every run, so that no code path (a message's
        // length, a string's small-buffer storage) differs between two runs of the same inputs, and the
        // fuzz gate's fixed-seed run is the same on every machine.
        char pid[16];
        std::snprintf(pid, sizeof pid, "%010ld", static_cast<long>(::getpid()));
        std::filesystem::path d = std::filesystem::temp_directory_path() / (std::string("reliefdf-fuzz-") + pid);
        std::filesystem::create_directories(d);
        return d;
    }();
    std::filesystem::path path = dir / ("input" + extension);
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    return path;
}

}  // namespace reliefdf::fuzz
