// The signature check that picks one OpenImageIO reader per file (image_signature.h).
#include "image_signature.h"

#include <array>
#include <cctype>
#include <fstream>
#include <string_view>

namespace reliefdf {
namespace {

struct Signature {
    const char* format;  ///< OpenImageIO's format name
    std::string_view magic;
};

using namespace std::string_view_literals;
// PNG (PNG spec 5.2), JPEG SOI + marker, TIFF II*\0 / MM\0* (BigTIFF: + for *), OpenEXR 20000630,
// BMP "BM", Radiance "#?" (RADIANCE or RGBE follows), PNM P1-P6 (P7 PAM is not read by OpenImageIO's
// PNM reader).
const std::array<Signature, 15> kSignatures = {{
    {"png", "\x89PNG\r\n\x1a\n"sv},
    {"jpeg", "\xff\xd8\xff"sv},
    {"tiff", "II*\0"sv},
    {"tiff", "MM\0*"sv},
    {"tiff", "II+\0"sv},  // BigTIFF
    {"tiff", "MM\0+"sv},
    {"openexr", "\x76\x2f\x31\x01"sv},
    {"bmp", "BM"sv},
    {"hdr", "#?"sv},
    {"pnm", "P1"sv},
    {"pnm", "P2"sv},
    {"pnm", "P3"sv},
    {"pnm", "P4"sv},
    {"pnm", "P5"sv},
    {"pnm", "P6"sv},
}};

}  // namespace

std::string checked_image_formats() { return "PNG, JPEG, TIFF, OpenEXR, PNM, BMP, Radiance HDR and Targa"; }

std::optional<std::string> checked_image_format(const std::filesystem::path& path) {
    std::array<char, 8> head{};
    std::ifstream in(path, std::ios::binary);
    in.read(head.data(), head.size());
    const std::string_view bytes(head.data(), std::size_t(in.gcount()));
    for (const Signature& s : kSignatures)
        if (bytes.starts_with(s.magic)) return s.format;
    std::string extension = path.extension().string();
    for (char& c : extension) c = char(std::tolower(static_cast<unsigned char>(c)));
    if (extension == ".tga" || extension == ".tpic") return "targa";
    return std::nullopt;
}

}  // namespace reliefdf
