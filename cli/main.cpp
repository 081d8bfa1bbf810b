// reliefdf: bake height maps into distance volumes and inspect them.
#include <iostream>
#include <new>

#include "command_line.h"
#include "commands.h"
#include "reliefdf/io/atomic_file.h"
#include "reliefdf/runtime/error.h"

int main(int argc, char** argv) {
    using namespace reliefdf;
    // Ctrl-C or a kill during a write leaves no temporary beside the target.
    remove_temporaries_on_termination_signals();
    cli::CommandLine command_line;
    if (const auto exit_code = command_line.parse(argc, argv, std::cout, std::cerr)) return *exit_code;

    try {
        return command_line.run();
    } catch (const cli::UsageError& e) {
        std::cerr << "reliefdf: usage error: " << one_line(e.what()) << " (see reliefdf --help)\n";
        return cli::kExitUsage;
    } catch (const Error& e) {
        std::cerr << "reliefdf: error: " << one_line(e.what()) << "\n";
    } catch (const std::bad_alloc&) {
        std::cerr << "reliefdf: error: out of memory (a smaller volume, frame or texture needs less)\n";
    } catch (const std::exception& e) {
        std::cerr << "reliefdf: error: " << one_line(e.what()) << "\n";
    }
    return cli::kExitFailure;
}
