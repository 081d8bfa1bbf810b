#pragma once
/// @file metadata_reader.h
/// @brief (internal) The one reader of reliefdf's metadata fields, shared by both codecs: a .vdb
/// grid's metadata and an .exr header's attributes are both typed key-value maps, so the rules for
/// reading them (a field's type, the dimension and version ranges, wrap modes, prefixed parameter
/// sets) are written here once. Each codec supplies a MetadataSource: how its container looks up a
/// key and how its messages name a field.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "reliefdf/runtime/volume.h"

namespace reliefdf::detail {

/// What a file says about its horizon map before its values are read.
struct HorizonHeader {
    int sectors = 0;               ///< in [kMinHorizonSectors, kMaxHorizonSectors]
    double min_elevation_deg = 0;  ///< in (0, 90)
};

class MetadataSource {
public:
    /// One entry: its value when it has one of the three parameter types, and the library's name of
    /// its type (for messages).
    struct Entry {
        std::optional<ParameterValue> value;
        std::string type_name;
    };
    virtual ~MetadataSource() = default;
    virtual std::optional<Entry> find(const std::string& key) const = 0;
    virtual std::vector<std::string> keys() const = 0;
    /// How messages name the entry under `key`, e.g. "attribute 'reliefdf:width'".
    virtual std::string field(const std::string& key) const = 0;
    /// The message for a missing entry.
    virtual std::string missing(const std::string& key) const = 0;
    /// What a message about the container as a whole starts with: "" or e.g. "grid 'donnelly' has ".
    virtual std::string subject() const = 0;
    /// The format's name of the 64-bit (VDB) or 32-bit (EXR) integer type.
    virtual std::string integer_type() const = 0;
};

/// Reads fields of `source`, a container in the file at `path`; every failure is throw_invalid()
/// with the field named as the format names it.
class MetadataReader {
public:
    MetadataReader(const MetadataSource& source, const std::filesystem::path& path) : source_(source), path_(path) {}

    std::int64_t integer(const std::string& key) const;
    double real(const std::string& key) const;
    std::string text(const std::string& key) const;
    /// An integer in 1..INT_MAX: a volume dimension.
    int dimension(const std::string& key) const;
    /// The layout version, which must be one this build reads (checked first: a later version may
    /// mean anything by the other fields).
    int format_version(const std::string& key) const;
    WrapMode wrap(const std::string& key) const;
    /// Every entry whose key starts with `prefix`, keyed by the rest; each must be an int, double or
    /// string.
    Parameters parameters(std::string_view prefix) const;
    /// The horizon map's kParamHorizonSectors and kParamMinElevationDeg, stored under `prefix`,
    /// each checked to be in range.
    HorizonHeader horizon(std::string_view prefix) const;

private:
    template <class T>
    T required(const std::string& key, const std::string& expected_type) const;

    const MetadataSource& source_;
    std::filesystem::path path_;
};

}  // namespace reliefdf::detail
