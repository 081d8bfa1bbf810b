#include "metadata_reader.h"

#include <climits>
#include <cmath>

#include "formats.h"

namespace reliefdf::detail {

template <class T>
T MetadataReader::required(const std::string& key, const std::string& expected_type) const {
    const std::optional<MetadataSource::Entry> entry = source_.find(key);
    if (!entry) throw_invalid(path_, source_.missing(key));
    const T* value = entry->value ? std::get_if<T>(&*entry->value) : nullptr;
    if (value == nullptr)
        throw_invalid(path_, source_.field(key) + " has type " + entry->type_name + ", expected " + expected_type);
    return *value;
}

std::int64_t MetadataReader::integer(const std::string& key) const {
    return required<std::int64_t>(key, source_.integer_type());
}

double MetadataReader::real(const std::string& key) const { return required<double>(key, "double"); }

std::string MetadataReader::text(const std::string& key) const { return required<std::string>(key, "string"); }

int MetadataReader::dimension(const std::string& key) const {
    const std::int64_t value = integer(key);
    if (value < 1 || value > INT_MAX)
        throw_invalid(path_, source_.field(key) + " is " + std::to_string(value) + ", outside 1.." + std::to_string(INT_MAX));
    return static_cast<int>(value);
}

int MetadataReader::format_version(const std::string& key) const {
    const std::int64_t version = integer(key);
    if (version < kOldestReadableFormatVersion || version > kFormatVersion)
        throw_invalid(path_, source_.subject() + "format version " + std::to_string(version) + ", this build reads " +
                                 std::to_string(kOldestReadableFormatVersion) + " to " + std::to_string(kFormatVersion));
    return static_cast<int>(version);
}

WrapMode MetadataReader::wrap(const std::string& key) const {
    const std::string text = this->text(key);
    const std::optional<WrapMode> mode = parse_wrap_mode(text);
    if (!mode)
        throw_invalid(path_, source_.field(key) + " is '" + text + "', expected '" + std::string(to_string(WrapMode::Repeat)) +
                                 "' or '" + std::string(to_string(WrapMode::Clamp)) + "'");
    return *mode;
}

Parameters MetadataReader::parameters(std::string_view prefix) const {
    Parameters out;
    for (const std::string& key : source_.keys()) {
        if (!key.starts_with(prefix)) continue;
        const std::optional<MetadataSource::Entry> entry = source_.find(key);
        if (!entry || !entry->value)
            throw_invalid(path_, source_.field(key) + " has type " + (entry ? entry->type_name : std::string("?")) +
                                     ", expected " + std::string(source_.integer_type()) + ", double or string");
        out[key.substr(prefix.size())] = *entry->value;
    }
    return out;
}

HorizonHeader MetadataReader::horizon(std::string_view prefix) const {
    const std::string sectors_key = std::string(prefix) + kParamHorizonSectors;
    const std::string elevation_key = std::string(prefix) + kParamMinElevationDeg;
    const std::int64_t sectors = integer(sectors_key);
    if (sectors < kMinHorizonSectors || sectors > kMaxHorizonSectors)
        throw_invalid(path_, source_.field(sectors_key) + " is " + std::to_string(sectors) + ", outside " +
                                 std::to_string(kMinHorizonSectors) + ".." + std::to_string(kMaxHorizonSectors));
    const double elevation = real(elevation_key);
    if (!(elevation > 0 && elevation < 90))
        throw_invalid(path_, source_.field(elevation_key) + " is " + to_string(ParameterValue(elevation)) +
                                 ", outside (0, 90) degrees");
    return {static_cast<int>(sectors), elevation};
}

}  // namespace reliefdf::detail
