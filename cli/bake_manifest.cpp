#include "bake_manifest.h"

#include <nlohmann/json.hpp>

#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <system_error>

#include "commands.h"
#include "reliefdf/io/volume_io.h"

namespace reliefdf::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const char* kBakesKey = "bakes";
const char* kInputKey = "input";
const char* kOutputKey = "output";

const char* json_type(const json& value) {
    if (value.is_boolean()) return "a boolean";
    if (value.is_number()) return "a number";
    if (value.is_string()) return "a string";
    if (value.is_array()) return "an array";
    if (value.is_object()) return "an object";
    return "null";
}

/// nlohmann's message without its "[json.exception.parse_error.101] " identifier.
std::string json_message(const json::exception& e) {
    const std::string text = e.what();
    const auto end = text.find("] ");
    return text.starts_with("[json.exception.") && end != std::string::npos ? text.substr(end + 2) : text;
}

/// The manifest's JSON. nlohmann's parser keeps the last of two equal keys in one object, so that
/// `"slices": 0, "slices": 8` would bake 8 slices silently: its callback collects each object's keys,
/// and a repeated one is refused. A number beyond a double's range is refused too, as a usage error.
json parse_manifest(std::istream& in, const std::string& where) {
    std::vector<std::set<std::string>> open_objects;  // the keys of each object being parsed, innermost last
    std::optional<std::string> repeated;
    const json::parser_callback_t collect_keys = [&](int, json::parse_event_t event, json& parsed) {
        if (event == json::parse_event_t::object_start) open_objects.emplace_back();
        else if (event == json::parse_event_t::object_end)
            open_objects.pop_back();
        else if (event == json::parse_event_t::key && !open_objects.back().insert(parsed.get<std::string>()).second &&
                 !repeated)
            repeated = parsed.get<std::string>();
        return true;
    };
    json manifest;
    try {
        manifest = json::parse(in, collect_keys);
    } catch (const json::parse_error& e) {
        throw UsageError(where + " is not JSON: " + json_message(e));
    } catch (const json::exception& e) {  // out_of_range.406: a number beyond a double's range
        throw UsageError(where + ": " + json_message(e));
    }
    if (repeated) throw UsageError(where + ": key '" + *repeated + "' appears twice in one object");
    return manifest;
}

/// A flag's value as the command line would spell it.
std::string flag_text(const json& value) { return value.is_string() ? value.get<std::string>() : value.dump(); }

/// The entry's flags as command-line words (CLI11 takes them in reverse order), each value's JSON
/// type checked against its flag's.
std::vector<std::string> entry_words(const json& entry, const std::vector<BakeFlag>& flags, const std::string& where) {
    std::map<std::string, FlagValue> kinds;
    for (const BakeFlag& flag : flags) kinds.emplace(flag.name, flag.value);
    std::vector<std::string> words;
    for (const auto& [key, value] : entry.items()) {
        if (key == kInputKey || key == kOutputKey) continue;
        const auto kind = kinds.find(key);
        if (kind == kinds.end())
            throw UsageError(where + ": unknown key '" + key + "' (expected input, output or a bake flag's name, e.g. slices)");
        const bool fits = kind->second == FlagValue::Boolean  ? value.is_boolean()
                          : kind->second == FlagValue::Number ? value.is_number()
                                                              : value.is_string();
        if (!fits)
            throw UsageError(where + ": '" + key + "' is " + json_type(value) + ", expected " +
                             (kind->second == FlagValue::Boolean  ? "a boolean"
                              : kind->second == FlagValue::Number ? "a number"
                                                                  : "a string"));
        words.push_back("--" + key + (kind->second == FlagValue::Boolean && !value.get<bool>() ? "=false" : ""));
        if (kind->second != FlagValue::Boolean) words.push_back(flag_text(value));
    }
    return {words.rbegin(), words.rend()};
}

fs::path entry_path(const json& entry, const char* key, const fs::path& base, const std::string& where) {
    const auto it = entry.find(key);
    if (it == entry.end()) throw UsageError(where + ": no '" + std::string(key) + "'");
    if (!it->is_string() || it->get<std::string>().empty())
        throw UsageError(where + ": '" + std::string(key) + "' is " + (it->is_string() ? "empty" : json_type(*it)) +
                         ", expected a file name");
    if (it->get<std::string>().find('\0') != std::string::npos)
        throw UsageError(where + ": '" + std::string(key) + "' holds a NUL character, which no file name can");
    const fs::path path(it->get<std::string>());
    return path.is_absolute() ? path : base / path;
}

BakeJob read_entry(const json& entry, const fs::path& base, const BakeFlags& defaults, const std::string& where) {
    if (!entry.is_object()) throw UsageError(where + " is " + std::string(json_type(entry)) + ", expected an object");
    BakeJob job;
    job.input = entry_path(entry, kInputKey, base, where);
    job.output = entry_path(entry, kOutputKey, base, where);
    if (!volume_format_from_path(job.output))
        throw UsageError(where + ": unknown output extension '" + printable(job.output.extension().string()) + "' (use " + std::string(kVolumeExtensions) + ")");
    BakeFlags flags = defaults;
    CLI::App parser;
    std::vector<std::string> words = entry_words(entry, add_bake_flags(&parser, flags), where);
    try {
        parser.parse(words);
        job.options = file_options(flags);
        check_file_bake_options(job.options);
    } catch (const CLI::ParseError& e) {
        throw UsageError(where + ": " + e.what());
    } catch (const UsageError& e) {
        throw UsageError(where + ": " + e.what());
    } catch (const std::invalid_argument& e) {
        throw UsageError(where + ": " + e.what());
    }
    return job;
}

}  // namespace

std::vector<BakeJob> read_bake_manifest(const fs::path& path, const BakeFlags& defaults) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec))
        throw Error("cannot read manifest " + quoted(path) + ": " +
                    (fs::exists(path, ec) ? "not a regular file" : "no such file"));
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error("cannot read manifest " + quoted(path));
    const std::string where = "manifest " + quoted(path);
    const json manifest = parse_manifest(in, where);
    if (!manifest.is_object()) throw UsageError(where + " is " + std::string(json_type(manifest)) + ", expected an object");
    for (const auto& [key, value] : manifest.items())
        if (key != kBakesKey) throw UsageError(where + ": unknown key '" + key + "' (expected bakes)");
    const auto bakes = manifest.find(kBakesKey);
    if (bakes == manifest.end() || !bakes->is_array()) throw UsageError(where + ": expected an array 'bakes'");

    const fs::path base = path.parent_path();  // empty for a manifest in the working directory
    std::vector<BakeJob> jobs;
    std::vector<std::string> names;
    for (std::size_t i = 0; i < bakes->size(); ++i) {
        const json& entry = (*bakes)[i];
        std::string name = "bakes[" + std::to_string(i) + "]";
        if (entry.is_object() && entry.contains(kInputKey) && entry[kInputKey].is_string())
            name += " (" + printable(entry[kInputKey].get<std::string>()) + ")";
        jobs.push_back(read_entry(entry, base, defaults, where + " " + name));
        names.push_back(name);
    }
    try {
        check_bake_jobs(jobs, [&](std::size_t i) { return names[i]; });
    } catch (const UsageError& e) {
        throw UsageError(where + ": " + e.what());
    }
    return jobs;
}

}  // namespace reliefdf::cli
