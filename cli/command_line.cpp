#include "command_line.h"

#include <string>
#include <vector>

#include "commands.h"
#include "reliefdf/runtime/error.h"

namespace reliefdf::cli {

CommandLine::CommandLine()
    : app_("reliefdf: bakes height maps into distance volumes for per-pixel displacement mapping", "reliefdf") {
    app_.set_version_flag("--version", "reliefdf " RELIEFDF_VERSION);
    app_.require_subcommand(1);
    bake_ = add_bake_command(app_);
    info_ = add_info_command(app_);
    compare_ = add_compare_command(app_);
    render_ = add_render_command(app_);
    view_ = add_view_command(app_);
}

std::optional<int> CommandLine::parse(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
    try {
        app_.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app_.exit(e, out, err);
    } catch (const CLI::CallForAllHelp& e) {
        return app_.exit(e, out, err);
    } catch (const CLI::CallForVersion& e) {
        return app_.exit(e, out, err);
    } catch (const CLI::ParseError& e) {
        // CLI11 reports `reliefdf frob` as "A subcommand is required"; name the word it did not know.
        const std::vector<std::string> rest = app_.remaining();
        if (app_.get_subcommands().empty() && !rest.empty()) {
            err << "reliefdf: usage error: unknown " << (rest.front().starts_with('-') ? "option" : "command") << " '"
                << one_line(rest.front()) << "' (expected bake, info, compare, render or view; see reliefdf --help)\n";
            return kExitUsage;
        }
        err << "reliefdf: usage error: " << one_line(e.what()) << " (see reliefdf --help)\n";
        return kExitUsage;
    }
    return std::nullopt;
}

int CommandLine::run() const {
    if (app_.got_subcommand("bake")) return bake_();
    if (app_.got_subcommand("compare")) return compare_();
    if (app_.got_subcommand("render")) return render_();
    if (app_.got_subcommand("view")) return view_();
    return info_();
}

}  // namespace reliefdf::cli
