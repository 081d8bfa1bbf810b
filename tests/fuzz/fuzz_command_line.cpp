// libFuzzer target: the `reliefdf` command-line parser. The input, split at NUL bytes, is argv after
// the program name. Parsing must end in an exit code or a parsed command; it never runs the command
// (that would bake and write files), so this covers CLI11, the flag validators and parse_number.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "command_line.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    std::vector<std::string> words{"reliefdf"};
    std::string word;
    for (std::size_t n = 0; n < size; ++n) {
        if (data[n] == 0) {
            words.push_back(word);
            word.clear();
        } else {
            word.push_back(static_cast<char>(data[n]));
        }
    }
    words.push_back(word);
    if (words.size() > 64) return 0;
    std::vector<const char*> argv;
    for (const std::string& w : words) argv.push_back(w.c_str());
    std::ostringstream out, err;
    reliefdf::cli::CommandLine command_line;
    const std::optional<int> exit_code = command_line.parse(static_cast<int>(argv.size()), argv.data(), out, err);
    // A usage error is one line.
    if (exit_code == 2 && err.str().find('\n') + 1 != err.str().size()) __builtin_trap();
    return 0;
}
