#include "reliefdf/io/atomic_file.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <climits>
#include <csignal>
#include <cstring>
#include <exception>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>

#include "reliefdf/runtime/error.h"

namespace reliefdf {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail(const fs::path& target, std::string_view reason) {
    throw Error("cannot write " + quoted(target) + ": " + one_line(reason));
}

std::string errno_message(int error, const char* fallback) {
    // iostreams do not promise to set errno; 0 means it was not set by the failing call.
    return error != 0 ? std::generic_category().message(error) : fallback;
}

// Checked before anything is created, so the usual mistakes (a typo in the directory) report the
// cause instead of whatever the first library to touch the file would say.
void check_destination(const fs::path& target) {
    const fs::path parent = target.parent_path().empty() ? fs::path(".") : target.parent_path();
    std::error_code ec;
    const fs::file_status parent_status = fs::status(parent, ec);
    if (parent_status.type() == fs::file_type::not_found) fail(target, std::generic_category().message(ENOENT));
    if (ec) fail(target, ec.message());
    if (!fs::is_directory(parent_status)) fail(target, std::generic_category().message(ENOTDIR));
    if (fs::is_directory(fs::status(target, ec))) fail(target, std::generic_category().message(EISDIR));
}

// ".<target name>.tmp-": every temporary of a target starts with it, followed by "<pid>-<n>".
std::string temporary_prefix(const fs::path& target) {
    // Appended piecewise: GCC 12 warns falsely (-Wrestrict, PR 105651) on "." + std::string.
    std::string name = ".";
    name += target.filename().string();
    return name + ".tmp-";
}

// Next to the target so the final rename stays within one file system (and is therefore atomic);
// hidden by the leading dot; the pid and a process-wide counter keep concurrent writers apart.
fs::path temporary_path_for(const fs::path& target) {
    static std::atomic<unsigned long> counter{0};
    return target.parent_path() / (temporary_prefix(target) + std::to_string(::getpid()) + "-" +
                                   std::to_string(counter.fetch_add(1, std::memory_order_relaxed)));
}

// The pid in a temporary's name ("<prefix><pid>-<n>", digits only), or nullopt for other names.
std::optional<pid_t> writer_of(std::string_view name, std::string_view prefix) {
    if (!name.starts_with(prefix)) return std::nullopt;
    name.remove_prefix(prefix.size());
    const std::size_t dash = name.find('-');
    if (dash == 0 || dash == std::string_view::npos || dash + 1 == name.size()) return std::nullopt;
    auto digits = [](std::string_view s) { return s.find_first_not_of("0123456789") == std::string_view::npos; };
    if (!digits(name.substr(0, dash)) || !digits(name.substr(dash + 1)) || dash > 9) return std::nullopt;
    return static_cast<pid_t>(std::stol(std::string(name.substr(0, dash))));
}

// Temporaries of `target` whose writer is gone: kill(pid, 0) fails with ESRCH only when no process
// has that pid. A pid that was reused by an unrelated process keeps its file (it is left, never
// wrongly removed). Best effort: a file that cannot be removed stays.
void remove_stale_temporaries_of(const fs::path& target) {
    const fs::path dir = target.parent_path().empty() ? fs::path(".") : target.parent_path();
    const std::string prefix = temporary_prefix(target);
    std::error_code ec;
    for (auto it = fs::directory_iterator(dir, ec); !ec && it != fs::directory_iterator(); it.increment(ec)) {
        const std::optional<pid_t> pid = writer_of(it->path().filename().string(), prefix);
        if (!pid || *pid == ::getpid() || *pid <= 0) continue;
        if (::kill(*pid, 0) == -1 && errno == ESRCH) {
            std::error_code ignored;
            if (it->is_regular_file(ignored)) fs::remove(it->path(), ignored);
        }
    }
}

// The temporaries open in this process, for the termination-signal handler: fixed slots of
// C strings, published with a release store once written, so the handler (which may only call
// async-signal-safe functions: unlink) reads complete paths or none.
struct OpenTemporaries {
    static constexpr std::size_t kSlots = 16;
    std::array<std::array<char, PATH_MAX>, kSlots> paths{};
    std::array<std::atomic<bool>, kSlots> used{};

    /// The slot holding `path`, or -1 when all are taken or the path is too long (then a signal
    /// leaves that file; a later write removes it as stale).
    int add(const fs::path& path) {
        const std::string& text = path.native();
        if (text.size() >= PATH_MAX) return -1;
        for (std::size_t s = 0; s < kSlots; ++s) {
            bool expected = false;
            if (!claimed[s].compare_exchange_strong(expected, true)) continue;
            std::memcpy(paths[s].data(), text.c_str(), text.size() + 1);
            used[s].store(true, std::memory_order_release);
            return int(s);
        }
        return -1;
    }
    void remove(int slot) {
        if (slot < 0) return;
        used[std::size_t(slot)].store(false, std::memory_order_release);
        claimed[std::size_t(slot)].store(false, std::memory_order_release);
    }
    void unlink_all() {
        for (std::size_t s = 0; s < kSlots; ++s)
            if (used[s].load(std::memory_order_acquire)) ::unlink(paths[s].data());
    }

private:
    std::array<std::atomic<bool>, kSlots> claimed{};
};

OpenTemporaries& open_temporaries() {
    static OpenTemporaries registry;  // constructed before any handler can see it (first write or install)
    return registry;
}

extern "C" void remove_temporaries_and_reraise(int signal) {
    open_temporaries().unlink_all();
    ::signal(signal, SIG_DFL);
    ::raise(signal);
}

// Owns the temporary from the moment it may exist: every exit that does not commit removes it.
class TemporaryFile {
public:
    explicit TemporaryFile(fs::path path) : path_(std::move(path)), slot_(open_temporaries().add(path_)) {
        // A leftover of a crashed process that had our pid; removing it first means we never write
        // through a stale symlink of that name.
        std::error_code ignored;
        fs::remove(path_, ignored);
    }
    TemporaryFile(const TemporaryFile&) = delete;
    TemporaryFile& operator=(const TemporaryFile&) = delete;
    ~TemporaryFile() {
        if (!committed_) {
            std::error_code ignored;
            fs::remove(path_, ignored);
        }
        open_temporaries().remove(slot_);
    }
    const fs::path& path() const { return path_; }
    /// After the rename the temporary's name is gone; a signal has nothing left to remove.
    void mark_committed() {
        open_temporaries().remove(slot_);
        slot_ = -1;
        committed_ = true;
    }

private:
    fs::path path_;
    int slot_;
    bool committed_ = false;
};

// std::ofstream cannot fsync; a second descriptor on the same inode can. Without it a crash shortly
// after the rename could leave the target empty on some file systems.
int sync_to_disk(const fs::path& file) {
    const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return errno;
    const int error = ::fsync(fd) == 0 ? 0 : errno;
    ::close(fd);
    return error;
}

// The file a symlink `target` names, or `target` itself when it is no link; `ec` set when the link
// cannot be resolved (a loop).
fs::path linked_file(const fs::path& target, std::error_code& ec) {
    if (!fs::is_symlink(fs::symlink_status(target, ec))) {
        ec.clear();  // not a link, or not there: the writer reports that itself
        return target;
    }
    return fs::weakly_canonical(target, ec);
}

// A target that is a symbolic link is written through, as cp does: the link stays and the file it
// names is replaced (atomically, in that file's directory). A dangling link is refused, as GNU cp
// refuses it: writing would create a file somewhere the user never named.
fs::path resolve_symlinks(const fs::path& target) {
    std::error_code ec;
    if (!fs::is_symlink(fs::symlink_status(target, ec))) return target;
    const fs::path resolved = linked_file(target, ec);
    if (ec) fail(target, ec.message());
    if (!fs::exists(resolved, ec)) fail(target, "it is a symbolic link to '" + resolved.string() + "', which does not exist");
    return resolved;
}

// Writes `write`'s bytes into `temporary` (beside `target`, symlinks resolved) and syncs them;
// failures throw the one-line Error naming `target`.
void write_temporary(const fs::path& target, const std::function<void(std::ofstream&)>& write,
                     const TemporaryFile& temporary) {
    std::ofstream out;
    errno = 0;
    out.open(temporary.path(), std::ios::out | std::ios::binary | std::ios::trunc);
    if (!out) fail(target, errno_message(errno, "cannot create a temporary file"));

    errno = 0;
    try {
        write(out);
    } catch (const std::exception& e) {
        fail(target, e.what());
    }
    // Libraries writing to a stream (OpenVDB in particular) do not all check it, so a full disk only
    // shows here.
    if (!out) fail(target, errno_message(errno, "write error"));
    errno = 0;
    out.close();
    if (!out) fail(target, errno_message(errno, "write error"));
    if (const int error = sync_to_disk(temporary.path()); error != 0) fail(target, errno_message(error, "sync error"));
}

}  // namespace

void write_files_atomically(const std::vector<FileWrite>& files) {
    std::vector<fs::path> targets;
    std::vector<std::unique_ptr<TemporaryFile>> temporaries;  // owned from before they exist
    for (const FileWrite& file : files) {
        targets.push_back(resolve_symlinks(file.target));
        check_destination(targets.back());
    }
    for (std::size_t i = 0; i < files.size(); ++i) {
        temporaries.push_back(std::make_unique<TemporaryFile>(temporary_path_for(targets[i])));
        write_temporary(targets[i], files[i].write, *temporaries.back());
    }
    for (std::size_t i = 0; i < files.size(); ++i) {
        std::error_code ec;
        fs::rename(temporaries[i]->path(), targets[i], ec);
        if (ec) fail(targets[i], ec.message());
        temporaries[i]->mark_committed();
    }
    for (const fs::path& target : targets) remove_stale_temporaries_of(target);
}

void write_file_atomically(const fs::path& target, const std::function<void(std::ofstream&)>& write) {
    write_files_atomically({{target, write}});
}

void remove_stale_temporaries(const fs::path& target) {
    std::error_code ec;
    const fs::path file = linked_file(target, ec);
    remove_stale_temporaries_of(ec ? target : file);
}

void remove_temporaries_on_termination_signals() {
    open_temporaries();  // constructed here, not first inside a handler
    struct sigaction action {};
    action.sa_handler = remove_temporaries_and_reraise;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESETHAND;
    for (const int signal : {SIGINT, SIGTERM, SIGHUP}) ::sigaction(signal, &action, nullptr);
}

void check_output_location(const fs::path& out) {
    std::error_code ec;
    // Before the extension: `-o some/dir` would otherwise be reported as an unknown extension ''.
    if (fs::is_directory(out, ec)) throw Error("cannot write '" + out.string() + "': is a directory");
    // Links are written through (write_file_atomically); one to nothing would fail only after the work.
    if (fs::is_symlink(fs::symlink_status(out, ec)) && !fs::exists(out, ec))
        throw Error("cannot write '" + out.string() + "': it is a symbolic link to a file that does not exist");
    const fs::path dir = out.has_parent_path() ? out.parent_path() : fs::path(".");
    if (!fs::is_directory(dir, ec))
        throw Error("cannot write '" + out.string() + "': " +
                    (fs::exists(dir, ec) ? "'" + dir.string() + "' is not a directory"
                                         : "directory '" + dir.string() + "' does not exist"));
}

}  // namespace reliefdf
