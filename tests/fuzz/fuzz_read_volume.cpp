// libFuzzer target: read_volume() on arbitrary bytes, as .vdb, .exr or .ktx2 (RELIEFDF_FUZZ_EXTENSION).
// Every input must either read (and then be a valid volume) or throw reliefdf::Error; anything else,
// including a sanitizer report, another exception or an allocation past -malloc_limit_mb, is a finding.
#include <cstddef>
#include <cstdint>

#include "fuzz_input_file.h"
#include "reliefdf/runtime/error.h"
#include "reliefdf/io/volume_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::filesystem::path path = reliefdf::fuzz::write_input_file(data, size, RELIEFDF_FUZZ_EXTENSION);
    try {
        const reliefdf::Volume volume = reliefdf::read_volume(path);
        // Accepted: what the reader returns must be self-consistent.
        for (const reliefdf::Grid& grid : volume.grids)
            if (grid.values.size() != volume.shape.voxel_count()) __builtin_trap();
    } catch (const reliefdf::Error&) {
    }
    return 0;
}
