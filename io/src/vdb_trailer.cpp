// The .vdb integrity trailer: encoding and verification (layout in vdb_trailer.h); the file UUID.
#include "vdb_trailer.h"

#include <openssl/evp.h>

#include <algorithm>
#include <array>
#include <bit>
#include <limits>
#include <memory>

#include "formats.h"
#include "reliefdf/runtime/error.h"

namespace reliefdf::detail {
namespace {

constexpr std::uint32_t kTrailerVersion = 1;
constexpr std::string_view kMagic = "RELIEFDF-TRAILER";
constexpr std::size_t kFieldBytes = 40;   // the hashed fields before the digest
constexpr std::size_t kDigestBytes = 32;  // SHA-256
static_assert(kFieldBytes + kDigestBytes + kMagic.size() == kVdbTrailerBytes);

using Digest = std::array<unsigned char, kDigestBytes>;

// SHA-256 of `payload` followed by `fields`, by OpenSSL.
Digest sha256(std::string_view payload, std::string_view fields) {
    const std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> context(EVP_MD_CTX_new(), EVP_MD_CTX_free);
    Digest digest{};
    unsigned int length = 0;
    if (!context || EVP_DigestInit_ex(context.get(), EVP_sha256(), nullptr) != 1 ||
        EVP_DigestUpdate(context.get(), payload.data(), payload.size()) != 1 ||
        EVP_DigestUpdate(context.get(), fields.data(), fields.size()) != 1 ||
        EVP_DigestFinal_ex(context.get(), digest.data(), &length) != 1 || length != digest.size())
        throw Error("SHA-256 (OpenSSL) failed");
    return digest;
}

void put_le(std::string& out, std::uint64_t value, int bytes) {
    for (int b = 0; b < bytes; ++b) out.push_back(static_cast<char>((value >> (8 * b)) & 0xff));
}

std::uint64_t get_le(std::string_view in, std::size_t offset, int bytes) {
    std::uint64_t value = 0;
    for (int b = bytes - 1; b >= 0; --b) value = (value << 8) | static_cast<unsigned char>(in[offset + std::size_t(b)]);
    return value;
}

std::string encode_fields(std::uint64_t payload_bytes, const VolumeShape& shape, std::uint32_t grid_count) {
    std::string fields;
    put_le(fields, kTrailerVersion, 4);
    put_le(fields, grid_count, 4);
    put_le(fields, payload_bytes, 8);
    put_le(fields, std::uint32_t(shape.width), 4);
    put_le(fields, std::uint32_t(shape.height), 4);
    put_le(fields, std::uint32_t(shape.slices), 4);
    put_le(fields, 0, 4);
    put_le(fields, std::bit_cast<std::uint64_t>(shape.depth_texels), 8);
    return fields;
}

// A magic that differs from ours in a few bytes is our trailer, damaged; anything further off is no
// trailer at all. Four of sixteen bytes is far beyond what damage to one block of a file does, and far
// below what chance matches (sixteen random bytes agree with the magic in fewer than one byte on average).
bool is_damaged_magic(std::string_view tail) {
    std::size_t differing = 0;
    for (std::size_t n = 0; n < kMagic.size(); ++n) differing += tail[n] != kMagic[n];
    return differing <= 4;
}

}  // namespace

void replace_vdb_uuid(std::string& stream, std::string_view written) {
    if (written.size() != kVdbUuidChars || stream.size() < kVdbUuidOffset + kVdbUuidChars ||
        std::string_view(stream).substr(kVdbUuidOffset, kVdbUuidChars) != written)
        throw Error("OpenVDB wrote its file UUID elsewhere than at byte " + std::to_string(kVdbUuidOffset) +
                    " of its header (another OpenVDB version?)");
    const std::string_view bytes(stream);
    Digest digest = sha256(bytes.substr(0, kVdbUuidOffset), bytes.substr(kVdbUuidOffset + kVdbUuidChars));
    digest[6] = static_cast<unsigned char>((digest[6] & 0x0f) | 0x80);  // version 8
    digest[8] = static_cast<unsigned char>((digest[8] & 0x3f) | 0x80);  // variant 10 (RFC 9562)
    constexpr std::string_view kHex = "0123456789abcdef";
    std::string uuid;
    for (std::size_t n = 0; n < 16; ++n) {
        if (n == 4 || n == 6 || n == 8 || n == 10) uuid.push_back('-');
        uuid.push_back(kHex[digest[n] >> 4]);
        uuid.push_back(kHex[digest[n] & 0x0f]);
    }
    stream.replace(kVdbUuidOffset, kVdbUuidChars, uuid);
}

std::string encode_vdb_trailer(std::string_view payload, const VolumeShape& shape, std::uint32_t grid_count) {
    std::string trailer = encode_fields(payload.size(), shape, grid_count);
    const Digest digest = sha256(payload, trailer);
    trailer.append(reinterpret_cast<const char*>(digest.data()), digest.size());
    trailer.append(kMagic);
    return trailer;
}

std::optional<VdbTrailer> verify_vdb_trailer(std::string_view file, const std::filesystem::path& path) {
    if (file.size() < kVdbTrailerBytes) return std::nullopt;
    const std::string_view trailer = file.substr(file.size() - kVdbTrailerBytes);
    const std::string_view magic = trailer.substr(kFieldBytes + kDigestBytes);
    if (magic != kMagic && !is_damaged_magic(magic)) return std::nullopt;

    const auto damaged = [&](const std::string& what) {
        return Error(quoted(path) + " is damaged: " + what);
    };
    if (magic != kMagic) throw damaged("the magic number of its integrity trailer is altered");
    const std::string_view fields = trailer.substr(0, kFieldBytes);
    const std::string_view payload = file.substr(0, file.size() - kVdbTrailerBytes);
    const Digest digest = sha256(payload, fields);
    if (!std::equal(digest.begin(), digest.end(), trailer.begin() + kFieldBytes,
                    [](unsigned char a, char b) { return a == static_cast<unsigned char>(b); })) {
        // Name the likeliest cause: a copy cut short or extended keeps a valid trailer of another length.
        if (get_le(fields, 8, 8) != payload.size())
            throw damaged("it is " + std::to_string(file.size()) + " bytes long, its integrity trailer records " +
                          std::to_string(get_le(fields, 8, 8) + kVdbTrailerBytes) + " (a cut or extended copy?)");
        throw damaged("its bytes do not match the SHA-256 its integrity trailer records");
    }
    // The digest covers the fields, so from here on they are what the writer wrote.
    if (const std::uint64_t version = get_le(fields, 0, 4); version != kTrailerVersion)
        throw Error(quoted(path) + " has integrity trailer version " + std::to_string(version) +
                    "; this reliefdf reads version " + std::to_string(kTrailerVersion) + " (a newer reliefdf wrote it?)");
    VdbTrailer result;
    result.grid_count = static_cast<std::uint32_t>(get_le(fields, 4, 4));
    result.payload_bytes = get_le(fields, 8, 8);
    if (result.payload_bytes != payload.size())
        throw_invalid(path, "its integrity trailer records a payload of " + std::to_string(result.payload_bytes) +
                                " bytes, the file holds " + std::to_string(payload.size()));
    const auto dimension = [&](std::size_t offset) {
        const std::uint64_t value = get_le(fields, offset, 4);
        return value > std::uint64_t(std::numeric_limits<int>::max()) ? -1 : static_cast<int>(value);
    };
    result.shape.width = dimension(16);
    result.shape.height = dimension(20);
    result.shape.slices = dimension(24);
    result.shape.depth_texels = std::bit_cast<double>(get_le(fields, 32, 8));
    if (auto problem = shape_problem(result.shape)) throw_invalid(path, "its integrity trailer records " + *problem);
    return result;
}

}  // namespace reliefdf::detail
