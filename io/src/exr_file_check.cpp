// The pre-check of OpenEXR files (exr_file_check.h), on OpenEXRCore.
#include "reliefdf/io/exr_file_check.h"

#include <openexr.h>

#include <array>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <utility>
#include <memory>
#include <set>
#include <system_error>

#include "reliefdf/io/compression_limit.h"

#include "file_bytes.h"

namespace reliefdf {
namespace {

// OpenEXRCore reports through a callback without user data, and allocates through one without it:
// both go through per-thread state set up around each check.
struct CoreCheckState {
    std::string message;
    std::size_t max_allocation = 0;
};
thread_local CoreCheckState* current_check = nullptr;

void remember_error(exr_const_context_t, exr_result_t, const char* message) {
    if (current_check != nullptr && current_check->message.empty() && message != nullptr) current_check->message = message;
}

// Caps each allocation OpenEXRCore makes while parsing: it already checks sizes against the file, and
// this holds even where it would not.
void* capped_allocation(std::size_t bytes) {
    if (current_check != nullptr && bytes > current_check->max_allocation) return nullptr;
    return std::malloc(bytes);
}

struct ContextCloser {
    void operator()(exr_context_t* context) const {
        exr_finish(context);
        delete context;
    }
};

std::size_t bytes_per_pixel(const exr_attr_chlist_t& channels) {
    std::size_t bytes = 0;
    for (int c = 0; c < channels.num_channels; ++c)
        bytes += channels.entries[c].pixel_type == EXR_PIXEL_HALF ? 2 : 4;
    return bytes;
}

std::optional<std::string> part_problem(exr_const_context_t context, int part, std::uint64_t file_bytes, bool allow_deep) {
    const std::string label = "part " + std::to_string(part) + " ";
    exr_storage_t storage{};
    if (exr_get_storage(context, part, &storage) != EXR_ERR_SUCCESS) return label + "has no storage type";
    if (!allow_deep && (storage == EXR_STORAGE_DEEP_SCANLINE || storage == EXR_STORAGE_DEEP_TILED))
        return label + "holds deep data";
    std::int32_t chunks = 0;
    if (exr_get_chunk_count(context, part, &chunks) != EXR_ERR_SUCCESS || chunks < 0)
        return label + "has no valid chunk count";
    // The offset table holds 8 bytes per chunk, in the file.
    if (std::uint64_t(chunks) * 8 > file_bytes)
        return label + "claims " + std::to_string(chunks) + " chunks, more than " + std::to_string(file_bytes) +
               " bytes can index";
    exr_attr_box2i_t window{};
    const exr_attr_chlist_t* channels = nullptr;
    if (exr_get_data_window(context, part, &window) != EXR_ERR_SUCCESS ||
        exr_get_channels(context, part, &channels) != EXR_ERR_SUCCESS || channels == nullptr)
        return label + "has no data window or channels";
    const double width = double(window.max.x) - double(window.min.x) + 1;
    double chunk_pixels = 0;
    if (storage == EXR_STORAGE_TILED || storage == EXR_STORAGE_DEEP_TILED) {
        std::uint32_t x = 0, y = 0;
        exr_tile_level_mode_t level{};
        exr_tile_round_mode_t round{};
        if (exr_get_tile_descriptor(context, part, &x, &y, &level, &round) != EXR_ERR_SUCCESS)
            return label + "has no tile description";
        chunk_pixels = double(x) * double(y);
    } else {
        std::int32_t lines = 0;
        if (exr_get_scanlines_per_chunk(context, part, &lines) != EXR_ERR_SUCCESS || lines < 1)
            return label + "has no scanlines per chunk";
        chunk_pixels = width * double(lines);
    }
    const double chunk_bytes = chunk_pixels * double(bytes_per_pixel(*channels));
    if (chunk_bytes > double(kMaxDecodedPerFileByte) * double(file_bytes))
        return label + "claims chunks of " + std::to_string(std::uint64_t(chunk_bytes)) + " decoded bytes in a file of " +
               std::to_string(file_bytes) + " bytes: more than any codec compresses";
    return std::nullopt;
}

// --- the header walk, as OpenEXR 3.1's C++ reader consumes it ---
//
// OpenEXRCore reads every attribute value as `size` bytes; the C++ reader reads fixed-size types by
// their type (whatever `size` says) and channel lists up to their terminating NUL. Where the two
// disagree they see different headers, and a file can pass Core yet make the C++ reader allocate
// gigabytes. This walk follows the C++ reader's consumption and refuses any header where it differs
// from the declared sizes, so that both libraries parse the same attributes. Hand-written: neither
// library exposes its header tokenizer.

class HeaderBytes {
public:
    explicit HeaderBytes(const std::string& bytes) : bytes_(bytes) {}
    std::size_t position() const { return at_; }
    std::size_t left() const { return bytes_.size() - at_; }
    std::optional<std::string> name() {  // NUL-terminated, at most 255 characters
        const std::size_t end = bytes_.find('\0', at_);
        if (end == std::string::npos || end - at_ > 255) return std::nullopt;
        std::string text = bytes_.substr(at_, end - at_);
        at_ = end + 1;
        return text;
    }
    std::optional<std::int64_t> i32() {
        if (left() < 4) return std::nullopt;
        std::uint32_t v = 0;
        for (int b = 3; b >= 0; --b) v = (v << 8) | static_cast<unsigned char>(bytes_[at_ + std::size_t(b)]);
        at_ += 4;
        return static_cast<std::int32_t>(v);
    }
    bool skip(std::uint64_t n) {
        if (n > left()) return false;
        at_ += std::size_t(n);
        return true;
    }

private:
    const std::string& bytes_;
    std::size_t at_ = 0;
};

// The bytes the C++ reader consumes for a fixed-size attribute type, or 0 if the type is not one.
std::size_t fixed_size(const std::string& type) {
    static const std::array<std::pair<const char*, std::size_t>, 24> kSizes = {{{"box2i", 16}, {"box2f", 16}, {"chromaticities", 32}, {"compression", 1}, {"double", 8}, {"envmap", 1}, {"float", 4}, {"int", 4}, {"keycode", 28}, {"lineOrder", 1}, {"m33f", 36}, {"m33d", 72}, {"m44f", 64}, {"m44d", 128}, {"rational", 8}, {"tiledesc", 9}, {"timecode", 8}, {"v2i", 8}, {"v2f", 8}, {"v2d", 16}, {"v3i", 12}, {"v3f", 12}, {"v3d", 24}, {"deepImageState", 1}}};
    for (const auto& [name, size] : kSizes)
        if (type == name) return size;
    return 0;
}

std::string printable(std::string text) {
    for (char& c : text)
        if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
    return text;
}

// Why the C++ reader would consume `value` (an attribute's declared `size` bytes) differently, or
// allocate more than they hold.
std::optional<std::string> value_problem(const std::string& type, std::int64_t size, HeaderBytes& in) {
    const std::size_t start = in.position();
    if (const std::size_t fixed = fixed_size(type)) {
        if (std::uint64_t(size) != fixed) return "has size " + std::to_string(size) + ", its type has " + std::to_string(fixed);
        return in.skip(fixed) ? std::nullopt : std::optional<std::string>("runs past the end of the file");
    }
    if (type == "chlist") {  // channels until an empty name: name, int32 type, 4 bytes, 2 int32 samplings
        for (;;) {
            const std::optional<std::string> channel = in.name();
            if (!channel) return "has a channel name without its NUL";
            if (channel->empty()) break;
            if (!in.skip(16)) return "runs past the end of the file";
        }
        if (in.position() - start != std::uint64_t(size)) return "holds " + std::to_string(in.position() - start) + " bytes of channels, declares " + std::to_string(size);
        return std::nullopt;
    }
    if (type == "preview") {  // width, height, then width x height RGBA bytes
        const std::optional<std::int64_t> w = in.i32(), h = in.i32();
        if (!w || !h) return "runs past the end of the file";
        const std::uint64_t pixels = std::uint64_t(std::uint32_t(*w)) * std::uint64_t(std::uint32_t(*h));
        if (pixels * 4 + 8 != std::uint64_t(size)) return "declares a preview of " + std::to_string(std::uint32_t(*w)) + "x" + std::to_string(std::uint32_t(*h)) + " in " + std::to_string(size) + " bytes";
        return in.skip(pixels * 4) ? std::nullopt : std::optional<std::string>("runs past the end of the file");
    }
    if (std::uint64_t(size) > in.left())
        return "declares " + std::to_string(size) + " bytes, and " + std::to_string(in.left()) + " bytes of the file are left";
    if (type == "stringvector") {  // strings of int32 length, until `size` bytes are read
        while (in.position() - start < std::uint64_t(size)) {
            const std::optional<std::int64_t> length = in.i32();
            if (!length || *length < 0 || in.position() - start + std::uint64_t(*length) > std::uint64_t(size))
                return "holds a string longer than the attribute";
            in.skip(std::uint64_t(*length));
        }
        return in.position() - start == std::uint64_t(size) ? std::nullopt : std::optional<std::string>("overruns its size");
    }
    in.skip(std::uint64_t(size));  // string, floatvector, opaque types: `size` bytes, allocated as declared
    return std::nullopt;
}

std::optional<std::string> walk_headers(const std::string& bytes) {
    HeaderBytes in(bytes);
    if (!in.skip(4)) return "it ends inside its magic number";
    const std::optional<std::int64_t> version = in.i32();
    if (!version) return "it ends inside its version field";
    const bool multi_part = (*version & 0x1000) != 0;
    for (int header = 0;; ++header) {
        // OpenEXRCore keeps the first of two attributes of one name, the C++ reader the last: a second
        // dataWindow (found by fuzz_read_exr) passed Core at 32 x 32 and made the C++ reader size its
        // line buffers for 12 million columns (1.5 GB).
        std::set<std::string> names;
        for (int attribute = 0;; ++attribute) {
            const std::optional<std::string> name = in.name();
            if (!name) return "header " + std::to_string(header) + " has an attribute name without its NUL";
            if (name->empty()) {
                if (attribute == 0 && header > 0) return std::nullopt;  // the empty header ending a multi-part list
                break;
            }
            if (!names.insert(*name).second)
                return "header " + std::to_string(header) + " has two attributes named '" + printable(*name) + "'";
            const std::optional<std::string> type = in.name();
            if (!type) return "attribute '" + printable(*name) + "' has a type name without its NUL";
            if (type->empty()) return "attribute '" + printable(*name) + "' has an empty type name";
            const std::optional<std::int64_t> size = in.i32();
            if (!size || *size < 0) return "attribute '" + printable(*name) + "' has no valid size";
            if (auto problem = value_problem(*type, *size, in))
                return "attribute '" + printable(*name) + "' (" + printable(*type) + ") " + *problem;
        }
        if (!multi_part) return std::nullopt;
    }
}

// The walk over a prefix of the file that grows until the walk no longer runs out of bytes: headers
// come first and are small, so the pixel data is never read. Headers needing more than the first
// 256 MiB are refused.
std::optional<std::string> layout_problem(const std::filesystem::path& path, std::uint64_t file_bytes) {
    constexpr std::size_t kMaxHeaderBytes = std::size_t(1) << 28;
    for (std::size_t prefix = std::size_t(1) << 20;; prefix *= 16) {
        const std::string bytes = detail::read_file_bytes(path, prefix);
        std::optional<std::string> problem = walk_headers(bytes);
        if (!problem || bytes.size() >= file_bytes || prefix >= kMaxHeaderBytes) return problem;
    }
}

}  // namespace

bool has_exr_magic(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::array<unsigned char, 4> magic{};
    return in.read(reinterpret_cast<char*>(magic.data()), magic.size()) &&
           magic == std::array<unsigned char, 4>{0x76, 0x2f, 0x31, 0x01};
}

std::optional<std::string> exr_file_problem(const std::filesystem::path& path, bool allow_deep) {
    std::error_code error;
    const std::uintmax_t file_bytes = std::filesystem::file_size(path, error);
    if (error) return "cannot tell its size: " + error.message();

    if (auto problem = layout_problem(path, file_bytes)) return problem;
    CoreCheckState state;
    state.max_allocation = std::size_t(file_bytes) + (std::size_t(1) << 20);
    current_check = &state;
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = remember_error;
    init.alloc_fn = capped_allocation;
    init.free_fn = std::free;
    auto context = std::unique_ptr<exr_context_t, ContextCloser>(new exr_context_t(nullptr));
    const exr_result_t started = exr_start_read(context.get(), path.c_str(), &init);
    std::optional<std::string> problem;
    if (started != EXR_ERR_SUCCESS || !state.message.empty()) {
        // OpenEXRCore can report a header it could not parse and still return success from
        // exr_start_read, with default attributes in place of the file's (found by fuzz_read_exr: an
        // attribute with an empty type name, then a dataWindow of 12 million columns that only the C++
        // reader saw): any error it reports refuses the file.
        problem = state.message.empty() ? std::string(exr_get_default_error_message(started)) : state.message;
    } else {
        int parts = 0;
        if (exr_get_count(*context, &parts) != EXR_ERR_SUCCESS || parts < 1) problem = "it has no parts";
        for (int part = 0; !problem && part < parts; ++part) problem = part_problem(*context, part, file_bytes, allow_deep);
    }
    context.reset();
    current_check = nullptr;
    return problem;
}

}  // namespace reliefdf
