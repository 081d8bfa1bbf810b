#pragma once
/// @file atomic_file.h
/// @brief Replace a file all at once: readers see either the old contents or the complete new ones.
/// Every file reliefdf writes (volumes, images, reports) goes through this one path. Implemented in
/// reliefdf::volume_io.

#include <filesystem>
#include <fstream>
#include <functional>
#include <vector>

namespace reliefdf {

/// Runs `write` on a binary stream to a fresh temporary file next to `target`, then renames it onto
/// `target`. On any failure (missing or non-directory parent, `write` throwing, an I/O error on the
/// stream, a failed rename) the temporary is removed, `target` is left as it was, and
/// reliefdf::Error("cannot write '<target>': <reason>") is thrown. The temporary is named
/// ".<target name>.tmp-<pid>-<n>"; after a successful rename, such temporaries of `target` left by
/// processes that no longer exist (a crash, SIGKILL) are removed too. A live writer's are never
/// touched. A `target` that is a symbolic link is written through, as cp does: the link stays and
/// the file it names is replaced; a link to nothing is refused.
void write_file_atomically(const std::filesystem::path& target, const std::function<void(std::ofstream&)>& write);

/// One file of write_files_atomically: its target and what writes its bytes.
struct FileWrite {
    std::filesystem::path target;
    std::function<void(std::ofstream&)> write;
};

/// Several files that belong together (a render and its heat map), as write_file_atomically writes
/// one: every temporary is written and synced first, and only then are they renamed onto their
/// targets, in order. A failure while writing any of them leaves every target as it was.
/// @note A rename failing after an earlier one succeeded leaves the earlier targets replaced; the
/// temporaries sit in their targets' directories, so this takes a file system that fails a rename
/// within one directory.
void write_files_atomically(const std::vector<FileWrite>& files);

/// Removes the temporaries of `target` whose writer process no longer exists, as a successful write
/// does. For runs that touch `target` without writing it (an output found up to date), so that a
/// killed writer's leftovers do not stay for ever.
void remove_stale_temporaries(const std::filesystem::path& target);

/// The checks every output path gets before any work starts, so that a run never fails at its end for
/// a path that could not have been written: throws reliefdf::Error with one line when `out` is a
/// directory, a symbolic link to nothing, or in a directory that does not exist. (Callers check the
/// extension themselves.)
void check_output_location(const std::filesystem::path& out);

/// Makes SIGINT, SIGTERM and SIGHUP remove the temporaries write_file_atomically has open before
/// the process ends by the signal as it would have (the default action). For programs; call it
/// once, before writing. Handlers the program installed for those signals are replaced.
void remove_temporaries_on_termination_signals();

}  // namespace reliefdf
