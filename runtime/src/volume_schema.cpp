#include "reliefdf/runtime/volume_schema.h"

#include <charconv>

#include "reliefdf/runtime/volume_sampler.h"

namespace reliefdf {

bool is_reserved_name(std::string_view name) {
    return name == kSurfaceName || name == kHorizonName ||
           (name.starts_with(kHorizonName) && name.size() > kHorizonName.size() && name[kHorizonName.size()] == '.');
}

std::string_view canonical_grid_name(std::string_view name) {
    // The one table of earlier spellings: earlier files named the unsafe variants "..._exact".
    if (name == "donnelly_exact") return kDonnellyUnsafeGrid;
    if (name == "refined_exact") return kRefinedUnsafeGrid;
    return name;
}

std::string cone_grid_name(int bin) { return std::string(kConeGridPrefix) + std::to_string(bin); }

std::optional<int> parse_cone_grid_name(std::string_view name) {
    if (!name.starts_with(kConeGridPrefix)) return std::nullopt;
    const std::string_view digits = name.substr(kConeGridPrefix.size());
    // Canonical decimal only ("cone07" is not cone 7): the name must round-trip.
    if (digits.empty() || (digits.size() > 1 && digits.front() == '0')) return std::nullopt;
    int bin = 0;
    const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), bin);
    if (error != std::errc() || end != digits.data() + digits.size() || bin < 0) return std::nullopt;
    return bin;
}

std::optional<Lookup> parse_lookup(std::string_view text) {
    if (text == kLookupTrilinear) return Lookup::Trilinear;
    if (text == kLookupNearest) return Lookup::Nearest;
    return std::nullopt;
}

std::string_view to_string(Lookup lookup) { return lookup == Lookup::Trilinear ? kLookupTrilinear : kLookupNearest; }

}  // namespace reliefdf
