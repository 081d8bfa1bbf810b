#pragma once
/// @file image_signature.h
/// @brief Which OpenImageIO reader a height map or colour image goes to: the one its content names,
/// from a short list of formats, never OpenImageIO's try-every-reader fallback.
///
/// OpenImageIO 2.4's ImageInput::open picks a reader by extension and, when that reader refuses
/// the file, tries every other reader it has (DPX, SGI, Softimage PIC, RLA, FITS, ICO, DICOM, RAW,
/// FFmpeg, ...): a file named .png that holds DPX bytes is read by the DPX reader. Several of those
/// readers write past their buffers on crafted files in 2.4.7 (fixed upstream in 3.1 and later), and
/// libFuzzer reaches them from a .png by way of the fallback. So the content is identified here, by
/// its signature, and only that format's reader opens it.
#include <filesystem>
#include <optional>
#include <string>

#include "reliefdf/image/image_readers.h"

namespace reliefdf {

/// The OpenImageIO format name ("png", "jpeg", "tiff", "openexr", "pnm", "bmp", "hdr", "targa")
/// of the file at `path`, by its first bytes, or nullopt when it is none of them. Targa has no
/// signature: a file with none of the others' signatures is Targa when its extension is .tga.
std::optional<std::string> checked_image_format(const std::filesystem::path& path);

}  // namespace reliefdf
