#pragma once
// Deterministic mutations of fuzz seeds, for the fuzz gate (scripts/fuzz.sh): mutation i of a run is
// a pure function of the seed files' bytes, the run's seed and i, the same on every machine and with
// every standard library. libFuzzer's own mutator is steered by the coverage each input reaches, and
// that coverage differs between two runs of one binary (measured: the same -seed and corpus gave
// different corpora after 6000 inputs), so a libFuzzer run cannot be a gate. Hand-written for that
// reason; libFuzzer (scripts/fuzz_explore.sh) remains the tool that finds new inputs.
//
// Only std::mt19937_64's raw output is used (its sequence is fixed by the C++ standard), reduced by
// modulo: std::uniform_int_distribution's algorithm is each library's own.

#include <cstddef>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace reliefdf::fuzz {

class SeedMutator {
public:
    /// @param seeds the seed files' bytes, in a fixed order (sorted by path); at least one.
    SeedMutator(std::vector<std::string> seeds, std::uint64_t run_seed) : seeds_(std::move(seeds)), run_seed_(run_seed) {}

    /// Mutation `index`: seed index % seed count, changed by 1 to 8 edits. Headers carry the claims
    /// that readers must check, so half of the positions fall in the first 512 bytes.
    std::string mutation(std::uint64_t index) const {
        std::mt19937_64 random(run_seed_ * 0x9e3779b97f4a7c15ull + index);
        const auto below = [&](std::uint64_t n) { return n == 0 ? 0 : random() % n; };
        std::string bytes = seeds_[index % seeds_.size()];
        const auto position = [&]() -> std::size_t {
            if (bytes.empty()) return 0;
            return std::size_t(below(2) == 0 ? below(std::min<std::uint64_t>(bytes.size(), 512)) : below(bytes.size()));
        };
        static constexpr std::uint32_t kInteresting[] = {0u, 1u, 0x7fu, 0x80u, 0xffu,
                                                         0x100u, 0xffffu, 0x10000u, 0x7fffffffu, 0x80000000u,
                                                         0xffffffffu, 0x40000000u, 0xfffffffeu, 16384u, 65535u};
        const std::uint64_t edits = 1 + below(8);
        for (std::uint64_t e = 0; e < edits; ++e) {
            switch (below(bytes.empty() ? 1 : 7)) {
                case 0: {  // insert a few random bytes (the only edit of an empty input)
                    const std::size_t at = position();
                    const std::string extra(std::size_t(1 + below(4)), char(below(256)));
                    bytes.insert(at, extra);
                    break;
                }
                case 1: bytes[position()] ^= char(1u << below(8)); break;  // flip a bit
                case 2: bytes[position()] = char(below(256)); break;       // set a byte
                case 3: {                                                  // an interesting 32-bit little-endian integer
                    const std::size_t at = position();
                    const std::uint32_t v = kInteresting[below(std::size(kInteresting))];
                    for (std::size_t b = 0; b < 4 && at + b < bytes.size(); ++b) bytes[at + b] = char(v >> (8 * b));
                    break;
                }
                case 4: bytes.resize(std::size_t(below(bytes.size()))); break;  // truncate
                case 5: {                                                       // erase a run
                    const std::size_t at = position();
                    bytes.erase(at, std::size_t(1 + below(64)));
                    break;
                }
                default: {  // copy a run of this or another seed over a position
                    const std::string& from = seeds_[std::size_t(below(seeds_.size()))];
                    if (from.empty()) break;
                    const std::size_t start = std::size_t(below(from.size()));
                    const std::string run = from.substr(start, std::size_t(1 + below(64)));
                    bytes.replace(position(), run.size(), run);
                    break;
                }
            }
        }
        return bytes;
    }

private:
    std::vector<std::string> seeds_;
    std::uint64_t run_seed_;
};

}  // namespace reliefdf::fuzz
