#pragma once
/// @file compression_limit.h
/// @brief How much one byte of a file can honestly decode to, the bound the readers hold a header's
/// claims to before allocating what it declares.
#include <cstdint>

namespace reliefdf {

/// No codec the readers meet turns one byte of a file into more than this many decoded bytes, or
/// samples: deflate, the most compressive of them (PNG, EXR's ZIP, TIFF), expands a byte to at most
/// about 1032 bytes, i.e. 8256 samples at 1 bit each; twice that leaves room for container overhead
/// and rounding. A header that claims more is damaged or hostile.
inline constexpr std::uint64_t kMaxDecodedPerFileByte = 16384;

}  // namespace reliefdf
