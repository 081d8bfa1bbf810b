// reliefdf: bake height maps into distance volumes and inspect them.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "commands.h"
#include "reliefdf/atomic_file.h"
#include "reliefdf/error.h"

int main(int argc, char** argv) {
    using namespace reliefdf;
    // Ctrl-C or a kill during a write leaves no temporary beside the target.
    remove_temporaries_on_termination_signals();
    CLI::App app{"reliefdf: bakes height maps into distance volumes for per-pixel displacement mapping", "reliefdf"};
    app.set_version_flag("--version", "reliefdf " RELIEFDF_VERSION);
    app.require_subcommand(1);
    std::function<int()> run_bake = cli::add_bake_command(app);
    std::function<int()> run_info = cli::add_info_command(app);
    std::function<int()> run_compare = cli::add_compare_command(app);

    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        // CLI11 reports `reliefdf frob` as "A subcommand is required"; name the word it did not know.
        const std::vector<std::string> rest = app.remaining();
        if (app.get_subcommands().empty() && !rest.empty()) {
            std::cerr << "reliefdf: usage error: unknown " << (rest.front().starts_with('-') ? "option" : "command")
                      << " '" << one_line(rest.front()) << "' (expected bake, info or compare; see reliefdf --help)\n";
            return cli::kExitUsage;
        }
        std::cerr << "reliefdf: usage error: " << one_line(e.what()) << " (see reliefdf --help)\n";
        return cli::kExitUsage;
    }

    try {
        if (app.got_subcommand("bake")) return run_bake();
        if (app.got_subcommand("compare")) return run_compare();
        return run_info();
    } catch (const cli::UsageError& e) {
        std::cerr << "reliefdf: usage error: " << one_line(e.what()) << " (see reliefdf --help)\n";
        return cli::kExitUsage;
    } catch (const Error& e) {
        std::cerr << "reliefdf: error: " << one_line(e.what()) << "\n";
    } catch (const std::bad_alloc&) {
        std::cerr << "reliefdf: error: out of memory (lower --max-voxels or the volume size)\n";
    } catch (const std::exception& e) {
        std::cerr << "reliefdf: error: " << one_line(e.what()) << "\n";
    }
    return cli::kExitFailure;
}
