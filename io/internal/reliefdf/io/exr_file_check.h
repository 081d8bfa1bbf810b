#pragma once
/// @file exr_file_check.h
/// @brief Checks an OpenEXR file's structure against its length before OpenEXR's C++ library reads it.
///
/// OpenEXR 3.1's C++ reader trusts what a header declares: it allocates an attribute's declared size,
/// a preview's width × height, one offset-table entry per chunk and line buffers for the data
/// window's width before it reads a byte of them. A fuzzed 2.5 KB file made it allocate 1.7 GB
/// (tests/fuzz/corpus/read_exr/). OpenImageIO reads EXR height maps through the same code.
/// The check walks the headers the way the C++ reader consumes them and refuses any attribute whose
/// declared size disagrees with that (so that every parser sees the same attributes), then runs
/// OpenEXR's own Core library (OpenEXRCore), which checks every size against the file, and bounds what
/// the C++ reader will allocate from the result.

#include <filesystem>
#include <optional>
#include <string>

namespace reliefdf {

/// Whether the file at `path` begins with the OpenEXR magic number.
bool has_exr_magic(const std::filesystem::path& path);

/// Why the OpenEXR file at `path` cannot be what its headers claim, or nullopt: an attribute's declared
/// size disagrees with what the C++ reader consumes or runs past the file, a header names one attribute
/// twice (the two libraries keep different ones), OpenEXRCore's header parse
/// fails (all sizes are checked against the file, and its allocations are capped), or a part
/// has more chunks than its offset table could hold in the file, or one chunk would decode to more
/// than kMaxDecodedPerFileByte (compression_limit.h) times the file's size, or it is deep
/// data (`allow_deep` false). One line, without the path.
std::optional<std::string> exr_file_problem(const std::filesystem::path& path, bool allow_deep = false);

}  // namespace reliefdf
