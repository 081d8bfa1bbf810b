#pragma once
// Expensive reference results (the CGAL exact hits the GPU tests hold the tracers to) computed once
// per build tree and read back by every later process. ctest runs each test of a binary in a process
// of its own (gtest_discover_tests), so a function-local static is recomputed in every one of them.
//
// The results go to a file beside the running executable (the build tree: a fresh build directory
// starts empty, and removing it removes them), named by a 64-bit key over everything they depend on.
// A file is only trusted when its size, its key, its count and the checksum of its values are those
// expected; anything else (another key, a short or corrupt file, no file) is recomputed and written
// anew. Writers write a temporary file in the same directory and rename() it into place, so that a
// reader of a concurrent process (ctest -j) sees either no file or a whole one; two processes that
// compute at once write equal bytes, and either rename may win.
//
// Linux only in effect: elsewhere there is no /proc/self/exe, nothing is cached and every process
// computes, as before. Header-only and independent of the library.

#include <link.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <utility>
#include <vector>

namespace reliefdf::test {

/// FNV-1a, 64 bits, written out here: std::hash is neither specified nor stable across builds and
/// library versions, and this key names a file that outlives the process. Not a cryptographic hash:
/// it tells inputs apart, it does not resist forgery (nobody forges the build tree's cache).
class Fnv1a64 {
public:
    Fnv1a64& bytes(const void* data, std::size_t size) {
        const auto* p = static_cast<const unsigned char*>(data);
        for (std::size_t i = 0; i < size; ++i) hash_ = (hash_ ^ p[i]) * 0x100000001b3ull;
        return *this;
    }
    /// A number as its bytes (native order: the cache never leaves the machine that wrote it).
    template <class T>
    requires std::is_arithmetic_v<T> || std::is_enum_v<T>
        Fnv1a64& value(T v) {
        return bytes(&v, sizeof v);
    }
    /// Length first, so that ("ab", "c") and ("a", "bc") differ.
    Fnv1a64& text(std::string_view s) {
        value(std::uint64_t(s.size()));
        return bytes(s.data(), s.size());
    }
    std::uint64_t digest() const { return hash_; }

private:
    std::uint64_t hash_ = 0xcbf29ce484222325ull;
};

/// The directory reference caches live in: reference-cache/ beside the running executable (nullopt
/// when the executable's path is unknown; then nothing is cached).
inline std::optional<std::filesystem::path> reference_cache_directory() {
    std::error_code ec;
    const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
    if (ec || exe.empty()) return std::nullopt;
    return exe.parent_path() / "reference-cache";
}

/// A hash of the code this process runs: the bytes of the executable and of every libreliefdf shared
/// library it loaded (the exact caster is in libreliefdf_reference; in a static build it is in the
/// executable). With this in a key, a cache cannot outlive the code that computed it: a rebuilt test
/// or library computes once more, with no version constant anyone must remember to bump.
inline std::uint64_t loaded_code_fingerprint() {
    static const std::uint64_t fingerprint = [] {
        std::vector<std::string> files;
        dl_iterate_phdr(
            [](dl_phdr_info* info, std::size_t, void* out) {
                const std::string name = info->dlpi_name != nullptr ? info->dlpi_name : "";
                if (std::filesystem::path(name).filename().string().starts_with("libreliefdf"))
                    static_cast<std::vector<std::string>*>(out)->push_back(name);
                return 0;
            },
            &files);
        std::sort(files.begin(), files.end());
        files.insert(files.begin(), "/proc/self/exe");
        Fnv1a64 h;
        for (const std::string& file : files) {
            std::ifstream in(file, std::ios::binary);
            const std::string bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
            h.text(std::filesystem::path(file).filename().string()).text(bytes);
        }
        return h.digest();
    }();
    return fingerprint;
}

namespace reference_cache_detail {

inline constexpr char kMagic[8] = {'R', 'D', 'F', 'R', 'E', 'F', 'C', '1'};
/// magic, key, count; then count doubles; then the FNV-1a of the doubles' bytes.
inline constexpr std::size_t kHeaderBytes = sizeof kMagic + 2 * sizeof(std::uint64_t);

inline std::uint64_t checksum(const std::vector<double>& values) {
    return Fnv1a64().bytes(values.data(), values.size() * sizeof(double)).digest();
}

inline void append(std::string& out, const void* data, std::size_t size) {
    out.append(static_cast<const char*>(data), size);
}

inline std::string hex(std::uint64_t v) {
    static constexpr char digits[] = "0123456789abcdef";
    std::string s(16, '0');
    for (int i = 15; i >= 0; --i, v >>= 4) s[std::size_t(i)] = digits[v & 15];
    return s;
}

}  // namespace reference_cache_detail

/// The cache file of `stem` under `key` in `directory`: <stem>-<key, 16 hex digits>.bin.
inline std::filesystem::path reference_cache_file(const std::filesystem::path& directory, std::string_view stem,
                                                  std::uint64_t key) {
    return directory / (std::string(stem) + "-" + reference_cache_detail::hex(key) + ".bin");
}

/// The `count` doubles `file` holds under `key`, bit for bit as written; nullopt unless the file is
/// exactly such a file (its size, magic, key, count and checksum).
inline std::optional<std::vector<double>> read_reference_cache(const std::filesystem::path& file, std::uint64_t key,
                                                               std::size_t count) {
    namespace d = reference_cache_detail;
    std::ifstream in(file, std::ios::binary);
    if (!in) return std::nullopt;
    const std::string bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    if (in.bad() || bytes.size() != d::kHeaderBytes + count * sizeof(double) + sizeof(std::uint64_t)) return std::nullopt;
    std::uint64_t stored_key = 0, stored_count = 0, stored_checksum = 0;
    const char* p = bytes.data();
    if (std::memcmp(p, d::kMagic, sizeof d::kMagic) != 0) return std::nullopt;
    std::memcpy(&stored_key, p + sizeof d::kMagic, sizeof stored_key);
    std::memcpy(&stored_count, p + sizeof d::kMagic + sizeof stored_key, sizeof stored_count);
    if (stored_key != key || stored_count != count) return std::nullopt;
    std::vector<double> values(count);
    std::memcpy(values.data(), p + d::kHeaderBytes, count * sizeof(double));
    std::memcpy(&stored_checksum, p + d::kHeaderBytes + count * sizeof(double), sizeof stored_checksum);
    if (stored_checksum != d::checksum(values)) return std::nullopt;
    return values;
}

/// Writes `values` under `key` to `file` whole or not at all: to a temporary file in the same
/// directory (named by the process and a counter, so that no two writers share it), renamed into
/// place. False when that failed (a read-only build tree, say); nothing is left behind then.
inline bool write_reference_cache(const std::filesystem::path& file, std::uint64_t key, const std::vector<double>& values) {
    namespace d = reference_cache_detail;
    static std::atomic<unsigned> counter = 0;
    std::error_code ec;
    std::filesystem::create_directories(file.parent_path(), ec);  // an existing directory is no error
    std::string bytes;
    bytes.reserve(d::kHeaderBytes + values.size() * sizeof(double) + sizeof(std::uint64_t));
    const std::uint64_t count = values.size(), sum = d::checksum(values);
    d::append(bytes, d::kMagic, sizeof d::kMagic);
    d::append(bytes, &key, sizeof key);
    d::append(bytes, &count, sizeof count);
    d::append(bytes, values.data(), values.size() * sizeof(double));
    d::append(bytes, &sum, sizeof sum);
    const std::filesystem::path temp =
        file.string() + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter.fetch_add(1));
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), std::streamsize(bytes.size()));
    out.close();
    if (out) std::filesystem::rename(temp, file, ec);  // atomic within a directory (POSIX rename)
    if (!out || ec) {
        std::filesystem::remove(temp, ec);
        return false;
    }
    return true;
}

/// How cached_reference came by its values.
enum class CacheSource {
    Read,      ///< from the file an earlier process wrote
    Computed,  ///< computed and written for the processes to come
    Uncached,  ///< computed; there is no cache directory, or the file could not be written
};

/// The `count` doubles `compute()` returns for `key`, read from the cache file of `stem` in `directory`
/// when it holds them, else computed and written there. After a write, the files of `stem` under other
/// keys (those of earlier builds) and temporary files left by killed writers of other keys are removed;
/// a process still reading one keeps its open file. `source`, when given, tells which happened.
template <class Compute>
std::vector<double> cached_reference(const std::optional<std::filesystem::path>& directory, std::string_view stem,
                                     std::uint64_t key, std::size_t count, Compute&& compute, CacheSource* source = nullptr) {
    auto tell = [&](CacheSource s) {
        if (source != nullptr) *source = s;
    };
    if (!directory) {
        tell(CacheSource::Uncached);
        return std::forward<Compute>(compute)();
    }
    const std::filesystem::path file = reference_cache_file(*directory, stem, key);
    if (std::optional<std::vector<double>> values = read_reference_cache(file, key, count)) {
        tell(CacheSource::Read);
        return std::move(*values);
    }
    std::vector<double> values = std::forward<Compute>(compute)();
    if (values.size() != count || !write_reference_cache(file, key, values)) {
        tell(CacheSource::Uncached);
        return values;
    }
    tell(CacheSource::Computed);
    // <stem>-<16 hex digits>.bin[.tmp.*]: this stem's files only, not those of a stem it is a prefix of.
    const std::string prefix = std::string(stem) + "-", ours = file.filename().string();
    std::error_code ec;
    for (auto it = std::filesystem::directory_iterator(*directory, ec); !ec && it != std::filesystem::directory_iterator();
         it.increment(ec)) {
        const std::string name = it->path().filename().string();
        if (!name.starts_with(prefix) || name.starts_with(ours) || name.size() < prefix.size() + 20) continue;
        const std::string_view digits = std::string_view(name).substr(prefix.size(), 16);
        if (std::all_of(digits.begin(), digits.end(), [](char c) { return std::isxdigit(static_cast<unsigned char>(c)); }) &&
            std::string_view(name).substr(prefix.size() + 16, 4) == ".bin") {
            std::error_code ignored;
            std::filesystem::remove(it->path(), ignored);
        }
    }
    return values;
}

}  // namespace reliefdf::test
