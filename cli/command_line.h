#pragma once
// The `reliefdf` command line: the subcommands registered on one CLI11 app, parsed apart from running
// them, so that the parser can be exercised alone (tests/fuzz/fuzz_command_line.cpp).

#include <CLI/CLI.hpp>

#include <functional>
#include <optional>
#include <ostream>

namespace reliefdf::cli {

class CommandLine {
public:
    CommandLine();
    CommandLine(const CommandLine&) = delete;
    CommandLine& operator=(const CommandLine&) = delete;

    /// Parses argv (argv[0] is the program name). Help, version and usage errors are printed to `out`
    /// and `err` (usage errors as one line) and their exit code returned; nullopt means a command is
    /// ready for run().
    std::optional<int> parse(int argc, const char* const* argv, std::ostream& out, std::ostream& err);
    /// Runs the parsed command and returns its exit code; failures throw reliefdf::Error (UsageError
    /// for a bad command line found only now), as commands.h describes.
    int run() const;

private:
    CLI::App app_;
    std::function<int()> bake_, info_, compare_, render_, view_;
};

}  // namespace reliefdf::cli
