// Runs a libFuzzer target's LLVMFuzzerTestOneInput on files, without libFuzzer: the normal test suite
// (release and sanitizer builds, any compiler) replays tests/fuzz/corpus/<target>/ and
// tests/fuzz/seeds/<target>/ through it, and the fuzz gate runs fixed mutations of the seeds.
// usage: fuzz_regression_<target> [--mutate N --seed S [--only I --save FILE]] FILE_OR_DIRECTORY...
//   without --mutate: every file, once;
//   --mutate N: mutations 0 .. N-1 of the files (seed_mutator.h), the same inputs on every machine; a
//   crash prints the mutation's number, and --only I --save FILE writes that one input to FILE.
// Every input is kilobytes: one that drives the process's peak resident memory past kMaxResidentBytes
// fails the run, in builds without a sanitizer (under ASan, whose shadow memory dominates the
// resident set, the test's ASAN_OPTIONS bound each allocation instead).
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <csignal>
#include <cstdlib>
#include <cstring>

#include <sys/resource.h>
#include <unistd.h>

#include "seed_mutator.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kJudgeResidentMemory = false;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kJudgeResidentMemory = false;
#else
constexpr bool kJudgeResidentMemory = true;
#endif
#else
constexpr bool kJudgeResidentMemory = true;
#endif

constexpr long kMaxResidentBytes = 1L << 30;

long peak_resident_bytes() {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return usage.ru_maxrss * 1024L;  // Linux reports kilobytes
}

// The mutation being run, for the report of a crash (written from a signal handler: no allocation).
char g_current[160] = "";
void report_current(int signal_number) {
    if (g_current[0] != '\0') {
        const char prefix[] = "\nfuzz gate: crashed on ";
        (void)!::write(2, prefix, sizeof prefix - 1);
        (void)!::write(2, g_current, std::strlen(g_current));
        (void)!::write(2, "\n", 1);
    }
    std::signal(signal_number, SIG_DFL);
    std::raise(signal_number);
}

bool exceeds_memory(const std::string& what) {
    if (!kJudgeResidentMemory || peak_resident_bytes() <= kMaxResidentBytes) return false;
    std::fprintf(stderr, "%s drove peak resident memory to %ld MiB, past %ld MiB\n", what.c_str(), peak_resident_bytes() >> 20,
                 kMaxResidentBytes >> 20);
    return true;
}

std::uint64_t parse_count(const char* flag, const char* text) {
    char* end = nullptr;
    const unsigned long long v = std::strtoull(text, &end, 10);
    if (end == text || *end != '\0') {
        std::fprintf(stderr, "%s takes a non-negative integer, not '%s'\n", flag, text);
        std::exit(2);
    }
    return v;
}

}  // namespace

int main(int argc, char** argv) {
    namespace fs = std::filesystem;
    std::uint64_t mutations = 0, seed = 0, only = 0;
    bool mutate = false, one = false;
    const char* save = nullptr;
    std::vector<fs::path> files;
    for (int a = 1; a < argc; ++a) {
        const std::string arg = argv[a];
        if ((arg == "--mutate" || arg == "--seed" || arg == "--only" || arg == "--save") && a + 1 < argc) {
            const char* value = argv[++a];
            if (arg == "--mutate") mutate = true, mutations = parse_count("--mutate", value);
            if (arg == "--seed") seed = parse_count("--seed", value);
            if (arg == "--only") one = true, only = parse_count("--only", value);
            if (arg == "--save") save = value;
        } else if (fs::is_directory(arg)) {
            for (const auto& entry : fs::directory_iterator(arg))
                if (entry.is_regular_file()) files.push_back(entry.path());
        } else {
            files.emplace_back(arg);
        }
    }
    std::sort(files.begin(), files.end());
    if (files.empty()) {
        std::fprintf(stderr, "no inputs\n");
        return 1;
    }
    std::vector<std::string> contents;
    for (const fs::path& file : files) {
        std::ifstream in(file, std::ios::binary);
        contents.emplace_back((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        if (!in.good() && !in.eof()) {
            std::fprintf(stderr, "cannot read %s\n", file.c_str());
            return 1;
        }
    }
    const auto run = [](const std::string& bytes) {
        LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    };
    if (!mutate) {
        for (std::size_t f = 0; f < files.size(); ++f) {
            run(contents[f]);
            if (exceeds_memory(files[f].string())) return 1;
        }
        std::printf("%zu inputs ran\n", files.size());
        return 0;
    }
    if (mutations == 0) {
        std::fprintf(stderr, "--mutate 0 runs nothing\n");
        return 1;
    }
    for (int s : {SIGABRT, SIGSEGV, SIGBUS, SIGILL, SIGFPE}) std::signal(s, report_current);
    const reliefdf::fuzz::SeedMutator mutator(contents, seed);
    for (std::uint64_t i = one ? only : 0; i < (one ? only + 1 : mutations); ++i) {
        const std::string bytes = mutator.mutation(i);
        if (save != nullptr) {
            std::ofstream(save, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
        }
        std::snprintf(g_current, sizeof g_current, "mutation %llu of seed %llu (replay: --mutate %llu --seed %llu --only %llu --save FILE)",
                      static_cast<unsigned long long>(i), static_cast<unsigned long long>(seed),
                      static_cast<unsigned long long>(mutations), static_cast<unsigned long long>(seed),
                      static_cast<unsigned long long>(i));
        run(bytes);
        if (exceeds_memory(g_current)) return 1;
    }
    g_current[0] = '\0';
    std::printf("%llu mutations of %zu seeds ran (seed %llu)\n", static_cast<unsigned long long>(one ? 1 : mutations),
                files.size(), static_cast<unsigned long long>(seed));
    return 0;
}
