#pragma once
/// @file image_readers.h
/// @brief Which OpenImageIO reader opens a height map or colour image (docs/reliability.md).
#include <string>

namespace reliefdf {

/// How the image reader is chosen.
/// @note OpenImageIO 2.4 tries every reader it has when the extension's reader refuses a file, and
///       several of Debian 12's 2.4.7 readers (DPX, SGI, Softimage PIC, DDS, ...) write past their
///       buffers on crafted files. Checked keeps hostile bytes away from all of them.
enum class ImageReaders {
    Checked,  ///< the reader of the format the file's signature names, among checked_image_formats()
    Any,      ///< OpenImageIO's own choice, every reader it has (the CLI's --unverified)
};

/// The formats ImageReaders::Checked reads, for messages and docs: "PNG, JPEG, ...".
std::string checked_image_formats();

}  // namespace reliefdf
