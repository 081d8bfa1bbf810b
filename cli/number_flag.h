#pragma once
// One rule for every numeric flag of the CLI: the whole value is a finite number within the flag's
// range, and a whole number for integer flags. CLI11's own checks are not enough: CLI::Range lets
// NaN through (every comparison with it is false), and its conversions accept what strtod accepts,
// infinities included.

#include <CLI/CLI.hpp>

#include <charconv>
#include <cmath>
#include <concepts>
#include <optional>
#include <string>
#include <string_view>

#include "reliefdf/runtime/option_range.h"

namespace reliefdf::cli {

/// `text` as a T when it is exactly one decimal number (an optional leading '+' allowed) that T
/// holds, finite; nullopt for anything else (NaN, ±Inf, overflow, fractions for integers, junk).
template <class T>
std::optional<T> parse_number(std::string_view text) {
    if (text.starts_with('+')) text.remove_prefix(1);
    T value{};
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (error != std::errc() || end != text.data() + text.size() || text.empty()) return std::nullopt;
    if constexpr (std::floating_point<T>)
        if (!std::isfinite(value)) return std::nullopt;
    return value;
}

/// `value` in its shortest round-trip form (1e-06, not 0.000001).
template <class T>
std::string format_number(T value) {
    char buffer[64];
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
    return std::string(buffer, result.ptr);
}

/// The check for a flag whose values lie in [lo, hi].
template <class T>
CLI::Validator number_in(T lo, T hi) {
    const std::string range = "[" + format_number(lo) + ", " + format_number(hi) + "]";
    const char* kind = std::integral<T> ? "a whole number" : "a finite number";
    return CLI::Validator(
        [lo, hi, range, kind](const std::string& text) {
            const std::optional<T> value = parse_number<T>(text);
            if (!value || *value < lo || *value > hi) return "'" + text + "' is not " + kind + " in " + range;
            return std::string();
        },
        "in " + range);
}

/// Adds option `name` bound to `target` (a number, or an optional one), checked by number_in.
template <class Target, class T>
CLI::Option* add_number(CLI::App* cmd, const std::string& name, Target& target, T lo, T hi, const std::string& help) {
    return cmd->add_option(name, target, help)->check(number_in<T>(lo, hi));
}

/// Adds option `name` checked by number_in over `range` (one of the library's option ranges).
template <class Target, class T>
CLI::Option* add_number(CLI::App* cmd, const std::string& name, Target& target, OptionRange<T> range, const std::string& help) {
    return add_number(cmd, name, target, range.lo, range.hi, help);
}

/// "WxH" with whole numbers 1 <= W, H <= 65536 (--resize, --size) (the number rule of every flag: no overflow, no junk).
inline std::optional<std::pair<int, int>> parse_size(const std::string& text) {
    const std::size_t x = text.find_first_of("xX");
    if (x == std::string::npos) return std::nullopt;
    const std::optional<int> w = parse_number<int>(std::string_view(text).substr(0, x));
    const std::optional<int> h = parse_number<int>(std::string_view(text).substr(x + 1));
    if (!w || !h || *w < 1 || *h < 1 || *w > 65536 || *h > 65536) return std::nullopt;
    return std::pair{*w, *h};
}

}  // namespace reliefdf::cli
