#include "reliefdf/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <exception>
#include <string>
#include <system_error>

#include "reliefdf/error.h"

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

// Next to the target so the final rename stays within one file system (and is therefore atomic);
// hidden by the leading dot; the pid and a process-wide counter keep concurrent writers apart.
fs::path temporary_path_for(const fs::path& target) {
    static std::atomic<unsigned long> counter{0};
    // Appended piecewise: GCC 12 warns falsely (-Wrestrict, PR 105651) on "." + std::string.
    std::string name = ".";
    name += target.filename().string();
    name += ".tmp-" + std::to_string(::getpid()) + "-" +
            std::to_string(counter.fetch_add(1, std::memory_order_relaxed));
    return target.parent_path() / name;
}

// Owns the temporary from the moment it may exist: every exit that does not commit removes it.
class TemporaryFile {
public:
    explicit TemporaryFile(fs::path path) : path_(std::move(path)) {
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
    }
    const fs::path& path() const { return path_; }
    void mark_committed() { committed_ = true; }

private:
    fs::path path_;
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

}  // namespace

void write_file_atomically(const fs::path& target, const std::function<void(std::ofstream&)>& write) {
    check_destination(target);
    TemporaryFile temporary(temporary_path_for(target));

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

    std::error_code ec;
    fs::rename(temporary.path(), target, ec);
    if (ec) fail(target, ec.message());
    temporary.mark_committed();
}

}  // namespace reliefdf
