// The checked opening and reading of images through OpenImageIO (image_input.h).
#include "image_input.h"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <exception>
#include <fstream>
#include <mutex>
#include <new>
#include <optional>
#include <string>
#include <system_error>

#include "image_signature.h"
#include "png_file_check.h"
#include "reliefdf/runtime/error.h"
#include "reliefdf/io/compression_limit.h"
#include "reliefdf/io/exr_file_check.h"

namespace reliefdf {
namespace {

/// Points stderr at /dev/null while alive. libpng's default error handler, which OIIO 2.4's PNG reader
/// keeps, prints "libpng error: ..." on stderr before OIIO reports the same failure through geterror();
/// the caller reports it once, as one line. Only used around OIIO calls, which run on this thread.
/// File descriptor 2 belongs to the process, so images read on several threads at once (a batch bake)
/// share one silence: the first to enter redirects it, the last to leave restores it. Anything else
/// the process writes to stderr meanwhile is lost too; the CLI's batch prints after its bakes.
/// @note Fuzz builds (RELIEFDF_FUZZ) keep stderr: a sanitizer's or libFuzzer's report of a finding
///       inside an OIIO call would otherwise go to /dev/null with it.
class QuietStderr {
public:
    QuietStderr() {
        if (!kSilence) return;
        const std::lock_guard lock(mutex());
        if (users()++ > 0) return;
        std::fflush(stderr);
        saved() = ::dup(STDERR_FILENO);
        const int null = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
        if (saved() >= 0 && null >= 0) ::dup2(null, STDERR_FILENO);
        if (null >= 0) ::close(null);
    }
    QuietStderr(const QuietStderr&) = delete;
    QuietStderr& operator=(const QuietStderr&) = delete;
    ~QuietStderr() {
        if (!kSilence) return;
        const std::lock_guard lock(mutex());
        if (--users() > 0) return;
        std::fflush(stderr);
        if (saved() >= 0) {
            ::dup2(saved(), STDERR_FILENO);
            ::close(saved());
            saved() = -1;
        }
    }

private:
#ifdef RELIEFDF_FUZZ
    static constexpr bool kSilence = false;
#else
    static constexpr bool kSilence = true;
#endif
    static std::mutex& mutex() {
        static std::mutex m;
        return m;
    }
    static int& users() {
        static int count = 0;
        return count;
    }
    static int& saved() {
        static int fd = -1;
        return fd;
    }
};

/// Runs one OpenImageIO call. OIIO's readers report failures through geterror(), but some throw
/// (the fmt formatting of a reader's message, std::length_error or std::bad_alloc from a damaged
/// header): those become the one-line Error too, with stderr restored on the way out.
template <class Call>
auto call_oiio(const std::filesystem::path& path, const char* action, Call&& call) {
    try {
        QuietStderr quiet;
        return call();
    } catch (const std::bad_alloc&) {
        throw Error("cannot " + std::string(action) + " " + quoted(path) + ": out of memory");
    } catch (const std::exception& e) {
        throw Error("cannot " + std::string(action) + " " + quoted(path) + ": " + first_line(e.what(), "the file is corrupt"));
    }
}

/// Refuses, after the header is read and before any pixel is, the files a checked reader of Debian
/// 12's OpenImageIO 2.4.7 is known to decode past its buffers. OpenImageIO is not built with
/// AddressSanitizer, so the fuzz build sees its crashes and the heap damage found at free(), not its
/// silent out-of-bounds writes.
///  - TIFF with separated (CMYK) samples of fewer than 8 bits: the reader converts to 3 channels but
///    unpacks the samples for 4 (OpenImageIO issue 5315); a 666-byte tiled 4-bit CMYK file corrupts
///    the heap ("free(): corrupted unsorted chunks" in TIFFClose).
void refuse_known_reader_faults(const std::filesystem::path& path, const std::string& format, const OIIO::ImageSpec& spec) {
    constexpr int kPhotometricSeparated = 5;  // TIFF 6.0, PhotometricInterpretation
    if (format == "tiff" && spec.get_int_attribute("tiff:PhotometricInterpretation", -1) == kPhotometricSeparated &&
        spec.get_int_attribute("oiio:BitsPerSample", 8) < 8)
        throw Error("cannot read image " + quoted(path) +
                    ": a CMYK TIFF with fewer than 8 bits per sample is not read (OpenImageIO 2.4 decodes it past its "
                    "buffer); save it with 8 bits or as RGB");
}

/// Why OpenImageIO 2.4.7's BMP reader must not open the file at `path`, or nullopt: run-length coding
/// (RLE8, RLE4). That reader decodes an RLE image whole inside open(), into a buffer of the size the
/// header claims, before any size check can run, and indexes it by the header's pixel size whatever
/// the coding. Both were found by fuzz_height_map: a 75-byte 24-bit BMP marked RLE8 died with SIGSEGV
/// in read_native_scanline, and the same with a height of 67 million rows allocated gigabytes in
/// read_rle_image. Uncompressed and bit-field BMPs are read scanline by scanline after the checks.
std::optional<std::string> bmp_file_problem(const std::filesystem::path& path) {
    // BITMAPFILEHEADER (14 bytes), then BITMAPINFOHEADER or a successor: biSize at 14, biCompression
    // (4 bytes, little-endian) at 30. BITMAPCOREHEADER (biSize 12) has no compression field.
    std::array<unsigned char, 34> header{};
    std::ifstream file(path, std::ios::binary);
    file.read(reinterpret_cast<char*>(header.data()), header.size());
    if (file.gcount() != std::streamsize(header.size()) || header[0] != 'B' || header[1] != 'M') return std::nullopt;
    const auto little_endian = [&header](std::size_t at) {
        return unsigned(header[at]) | unsigned(header[at + 1]) << 8 | unsigned(header[at + 2]) << 16 |
               unsigned(header[at + 3]) << 24;
    };
    constexpr unsigned kRle8 = 1, kRle4 = 2;
    const unsigned compression = little_endian(30);
    if (little_endian(14) >= 40 && (compression == kRle8 || compression == kRle4))
        return std::string(
            "a run-length coded BMP is not read (OpenImageIO 2.4 decodes it whole before its size can "
            "be checked); save it uncompressed");
    return std::nullopt;
}

}  // namespace

std::string first_line(std::string text, const char* fallback) {
    if (auto nl = text.find('\n'); nl != std::string::npos) text.resize(nl);
    while (!text.empty() && (text.back() == ' ' || text.back() == '\r')) text.pop_back();
    return text.empty() ? fallback : text;
}

std::unique_ptr<OIIO::ImageInput> open_image_checked(const std::filesystem::path& path, ImageReaders readers) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) throw Error("cannot open " + quoted(path) + ": no such file");
    if (std::filesystem::is_directory(path, ec)) throw Error("cannot read " + quoted(path) + ": is a directory");
    // Devices, FIFOs and sockets have no end a decoder can rely on (/dev/zero never ends).
    if (!std::filesystem::is_regular_file(path, ec))
        throw Error("cannot read " + quoted(path) + ": not a regular file");
    // OpenImageIO picks its reader by content too, so any file with OpenEXR's magic number is checked:
    // OpenEXR's C++ reader allocates what the headers declare before reading it (exr_file_check.h).
    if (has_exr_magic(path))
        if (auto problem = exr_file_problem(path))
            throw Error("cannot read image " + quoted(path) + ": " + one_line(*problem));
    // libpng allocates what a chunk's length declares before reading it (png_file_check.h).
    if (has_png_signature(path))
        if (auto problem = png_file_problem(path))
            throw Error("cannot read image " + quoted(path) + ": " + one_line(*problem));
    if (auto problem = bmp_file_problem(path)) throw Error("cannot read image " + quoted(path) + ": " + *problem);
    // Heights are data: keep them as stored, not multiplied by an alpha channel.
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    std::unique_ptr<OIIO::ImageInput> in;
    if (readers == ImageReaders::Any) {
        in = call_oiio(path, "read image", [&] { return OIIO::ImageInput::open(path.string(), &config); });
        if (!in) throw Error("cannot read image " + quoted(path) + ": " + first_line(OIIO::geterror()));
    } else {
        const std::optional<std::string> format = checked_image_format(path);
        if (!format)
            throw Error("cannot read image " + quoted(path) + ": its content is none of " + checked_image_formats() +
                        " (--unverified lets OpenImageIO try every reader it has)");
        // Created by format name, the reader opens no file itself and falls back to no other reader.
        in = call_oiio(path, "read image", [&] { return OIIO::ImageInput::create(*format); });
        if (!in) throw Error("cannot read image " + quoted(path) + ": OpenImageIO has no " + *format + " reader");
        OIIO::ImageSpec opened;
        if (!call_oiio(path, "read image", [&] { return in->open(path.string(), opened, config); }))
            throw Error("cannot read image " + quoted(path) + ": " + first_line(in->geterror(), "not a valid image of its format"));
    }
    refuse_known_reader_faults(path, in->format_name(), in->spec());
    const OIIO::ImageSpec& spec = in->spec();
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0)
        throw Error("image " + quoted(path) + " is empty (" + std::to_string(spec.width) + "x" +
                    std::to_string(spec.height) + ", " + std::to_string(spec.nchannels) + " channels)");
    if (spec.depth > 1) throw Error("image " + quoted(path) + " is a volume image; a 2D height map is needed");
    return in;
}

void check_claimed_size(const std::filesystem::path& path, const OIIO::ImageSpec& spec, std::size_t max_pixels) {
    if (std::size_t(spec.width) * std::size_t(spec.height) > max_pixels)
        throw Error("image " + quoted(path) + " has " + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
                    " pixels, more than the memory guard allows");
    // A header that claims more samples than the file could decode to (compression_limit.h) is
    // refused before its pixels are allocated.
    std::error_code size_error;
    const std::uintmax_t file_bytes = std::filesystem::file_size(path, size_error);
    const std::uintmax_t samples = std::uintmax_t(spec.width) * std::uintmax_t(spec.height) * std::uintmax_t(spec.nchannels);
    if (!size_error && samples / kMaxDecodedPerFileByte > file_bytes)
        throw Error("image " + quoted(path) + " claims " + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
                    " pixels of " + std::to_string(spec.nchannels) + " channel(s) in " + std::to_string(file_bytes) +
                    " bytes, more than any format compresses: the file is damaged");
}

std::vector<float> read_all_channels(const std::filesystem::path& path, OIIO::ImageInput& in) {
    const OIIO::ImageSpec& spec = in.spec();
    std::vector<float> pixels(std::size_t(spec.width) * std::size_t(spec.height) * std::size_t(spec.nchannels));
    // OIIO converts integer formats to [0,1] floats; no colour transform is applied (heights are data).
    // Some readers (JPEG, TIFF) record an error for a truncated file yet return true, filling the
    // missing pixels with grey or zeros: a recorded error fails the read too.
    const bool read_ok = call_oiio(path, "read pixels of", [&] {
        return in.read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, pixels.data()) && !in.has_error();
    });
    if (!read_ok)
        throw Error("cannot read pixels of " + quoted(path) + ": " +
                    first_line(in.geterror(), "the file is truncated or corrupt"));
    call_oiio(path, "close", [&] { return in.close(); });
    return pixels;
}

}  // namespace reliefdf
