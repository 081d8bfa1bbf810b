// Runs a libFuzzer target's LLVMFuzzerTestOneInput on files, without libFuzzer: the normal test suite
// (release and sanitizer builds, any compiler) replays tests/fuzz/corpus/<target>/ through it.
// usage: fuzz_regression_<target> FILE_OR_DIRECTORY...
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

#include <sys/resource.h>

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

}  // namespace

int main(int argc, char** argv) {
    namespace fs = std::filesystem;
    std::vector<fs::path> files;
    for (int a = 1; a < argc; ++a) {
        if (fs::is_directory(argv[a])) {
            for (const auto& entry : fs::directory_iterator(argv[a]))
                if (entry.is_regular_file()) files.push_back(entry.path());
        } else {
            files.emplace_back(argv[a]);
        }
    }
    std::sort(files.begin(), files.end());
    if (files.empty()) {
        std::fprintf(stderr, "no inputs\n");
        return 1;
    }
    for (const fs::path& file : files) {
        std::ifstream in(file, std::ios::binary);
        const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        if (!in.good() && !in.eof()) {
            std::fprintf(stderr, "cannot read %s\n", file.c_str());
            return 1;
        }
        LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
        if (kJudgeResidentMemory && peak_resident_bytes() > kMaxResidentBytes) {
            std::fprintf(stderr, "%s drove peak resident memory to %ld MiB, past %ld MiB\n", file.c_str(),
                         peak_resident_bytes() >> 20, kMaxResidentBytes >> 20);
            return 1;
        }
    }
    std::printf("%zu inputs ran\n", files.size());
    return 0;
}
