#pragma once
/// @file volume_schema.h
/// @brief The names a baked volume is read and written by: grid names, the keys of each grid's
/// parameters and of the bake metadata, and their fixed values. The baker writes them, the codecs
/// carry them, the tracer and `reliefdf compare` read them back; this header is the only place they
/// are spelled. docs/algorithms.md explains the quantities; README.md "File formats" how each
/// format stores them. File metadata names and the cone grid prefix are string_views the codecs and
/// cone_grid_name() build names from; grid names and parameter keys are std::strings, so that they
/// key Parameters directly.
#include <optional>
#include <string>
#include <string_view>

namespace reliefdf {

// --- File metadata --------------------------------------------------------------------------

/// Names of the metadata on every grid of a .vdb. Grid parameters are stored as kMetaParamPrefix +
/// key, Volume::bake entries as kMetaBakePrefix + key, each as Int64, Double or String metadata.
inline constexpr std::string_view kMetaFormatVersion = "reliefdf_format_version";  ///< Int64
inline constexpr std::string_view kMetaVariant = "variant";                        ///< String, = grid name
inline constexpr std::string_view kMetaWidth = "width";                            ///< Int64
inline constexpr std::string_view kMetaHeight = "height";                          ///< Int64
inline constexpr std::string_view kMetaSlices = "slices";                          ///< Int64
inline constexpr std::string_view kMetaDepthTexels = "depth_texels";               ///< Double
inline constexpr std::string_view kMetaWrap = "wrap";                              ///< String
inline constexpr std::string_view kMetaSource = "source";                          ///< String
inline constexpr std::string_view kMetaBakePrefix = "bake:";
inline constexpr std::string_view kMetaParamPrefix = "param:";
/// File-level .vdb metadata, = "reliefdf".
inline constexpr std::string_view kMetaCreator = "creator";

/// The .exr header holds the same fields as attributes named kExrAttributePrefix + the kMeta* name
/// (width, height, slices, depth_texels, wrap, source; ints are 32-bit), parameters as
/// "reliefdf:bake:<key>" and "reliefdf:<grid>:<key>", and these of its own:
inline constexpr std::string_view kExrAttributePrefix = "reliefdf:";
inline constexpr std::string_view kExrFormatVersion = "reliefdf:format_version";  ///< int
inline constexpr std::string_view kExrAtlasCols = "reliefdf:atlas_cols";          ///< int
inline constexpr std::string_view kExrAtlasRows = "reliefdf:atlas_rows";          ///< int
/// The grid names in Volume::grids order (string, comma-separated): EXR sorts channels by name.
inline constexpr std::string_view kExrVariants = "reliefdf:variants";
/// 1 when the FLOAT channel kSurfaceName holds the surface samples in its slice-0 tile (format 2).
inline constexpr std::string_view kExrSurface = "reliefdf:surface";

/// A .ktx2 (one 3D texture, docs/file-format.md "KTX 2.0") carries the metadata as a JSON object in
/// the key/value entry kKtx2MetadataKey, and the float32 samples in entries of their own, named in
/// that JSON. Each of the binary entries' keys is 23 bytes (24 with its NUL), so that its value, a
/// run of little-endian float32s, starts 4-byte aligned as the KTX 2.0 specification asks.
inline constexpr std::string_view kKtx2MetadataKey = "reliefdf";
inline constexpr std::string_view kKtx2SurfaceKey = "reliefdf.surface.depths";  ///< Volume::surface_depth
inline constexpr std::string_view kKtx2HorizonKey = "reliefdf.horizon.values";  ///< HorizonMap::values()
inline constexpr std::string_view kKtx2Float32 = "float32le";                   ///< their "type" in the JSON

// --- Grid names -----------------------------------------------------------------------------

/// Donnelly's distance map: the Euclidean distance from each voxel centre to the relief (GPU Gems 2
/// ch. 8). Stored as the plain distance; steppers subtract VolumeShape::half_voxel_diagonal().
inline const std::string kDonnellyGrid = "donnelly";
/// The refined, cone-constrained map over the whole cone of view directions (Romanyuk & Dudnyk
/// 2017), safe for trilinear lookups as stored.
inline const std::string kRefinedGrid = "refined";
/// The unsafe variants (docs/algorithms.md, "The unsafe variants"): the paper's storage, kept to
/// measure what it gains and costs. Both are stepped as stored, with no margin, and both can step a
/// ray through the relief; a tracer still ends in the exact finish, so what they cost shows as
/// tunnelled rays and hit errors. Each carries kParamSafe = 0.
/// The Donnelly distances stepped without the trilinear margin m, as Donnelly's shader did.
inline const std::string kDonnellyUnsafeGrid = "donnelly_unsafe";
/// r(P) itself at the voxel centres (refined_unsafe.h), with the refined grid's cone parameter
/// kParamMaxAngleDeg.
inline const std::string kRefinedUnsafeGrid = "refined_unsafe";
/// The name a grid read from a file goes by: kDonnellyUnsafeGrid for "donnelly_exact" and
/// kRefinedUnsafeGrid for "refined_exact" (the spellings of earlier files), any other name as it
/// is. The readers (read_volume) and the parsers of variant names (parse_bake_variants, for
/// `bake --variant` and the manifest, and parse_trace_variant) take the earlier spellings through
/// it; nothing writes them.
std::string_view canonical_grid_name(std::string_view name);
/// The reserved name of the surface depth samples in both formats (no grid may use it).
inline const std::string kSurfaceName = "surface";
/// The reserved name of the optional horizon map (horizon_map.h, `bake --horizon S`), with its
/// parameters kParamHorizonSectors and kParamMinElevationDeg. In a .vdb: a float grid of width x
/// height x S voxels, voxel (i, j, s) = sample (i, j), azimuth s, in the same index-to-texel transform
/// as the distance grids. In an .exr: FLOAT channels kHorizonName + "." + c (the layer "horizon"),
/// channel c holding azimuths c·T … c·T + T − 1 in the atlas's T tiles, in slice order.
inline const std::string kHorizonName = "horizon";
/// Whether `name` is kept for the surface or the horizon map: kSurfaceName, kHorizonName, and every
/// name in the kHorizonName + "." layer.
bool is_reserved_name(std::string_view name);

/// The directional cone map of bin `bin` of the refined grid's ConeBinning: kConeGridPrefix + bin
/// in decimal ("cone3").
inline constexpr std::string_view kConeGridPrefix = "cone";
std::string cone_grid_name(int bin);
/// The bin of a cone grid name ("cone3" -> 3), or nullopt for any other name.
std::optional<int> parse_cone_grid_name(std::string_view name);

// --- Bake metadata (Volume::bake): where the height samples came from -------------------------

inline const std::string kBakeInvert = "invert";                     ///< int64 0/1: the image stored depth
inline const std::string kBakeChannel = "channel";                   ///< int64 index, or "luminance"
inline const std::string kBakeChannelLuminance = "luminance";        ///< Rec. 709 luminance of RGB(A)
inline const std::string kBakeSourceWidth = "source_width";          ///< int64, before any resize
inline const std::string kBakeSourceHeight = "source_height";        ///< int64
inline const std::string kBakeReliefdfVersion = "reliefdf_version";  ///< string
/// What the output was baked from, for incremental bakes (bake_file.h): the SHA-256 (64 lowercase
/// hex digits, string) of the input file's bytes and of canonical_bake_options().
inline const std::string kBakeInputSha256 = "input_sha256";
inline const std::string kBakeOptionsSha256 = "options_sha256";

// --- Grid parameters (Grid::parameters) ------------------------------------------------------

/// int64 0/1: whether a sphere tracer stepping the grid as documented can never pass the first hit.
/// Written as 0 on the unsafe variants; a grid without it is safe (every other grid reliefdf writes).
inline const std::string kParamSafe = "safe";
/// (is_safe() in volume.h reads it.)

/// How the grid was computed (string; values below).
inline const std::string kParamMethod = "method";
inline const std::string kMethodExactCgal = "exact_cgal_aabb";           ///< donnelly, --exact
inline const std::string kMethodLowerEnvelope = "lower_envelope_bound";  ///< donnelly, fast bake
inline const std::string kMethodConeSweep = "cone_sweep_bound";          ///< refined and cones
inline const std::string kMethodDirectionSearch = "direction_search";    ///< refined_unsafe
/// refined_unsafe: the search's stopping distance to the lower bound, texels (double).
inline const std::string kParamToleranceTexels = "tolerance_texels";

// Donnelly, fast bake.
inline const std::string kParamExactBandTexels = "exact_band_texels";       ///< double
inline const std::string kParamLateralSubdivision = "lateral_subdivision";  ///< int64
inline const std::string kParamSlicesInterpolated = "slices_interpolated";  ///< int64 0/1

// Refined and cone grids: every one carries all of these, with the same values.
/// The lookup the stored values are safe for (string; Lookup of volume_sampler.h). A grid without
/// it is trilinear.
inline const std::string kParamLookup = "lookup";
inline const std::string kLookupTrilinear = "trilinear";  ///< safe for a blend of the 8 voxels around a point
inline const std::string kLookupNearest = "nearest";      ///< safe for the voxel whose cell holds the point
/// θmax: the largest angle (degrees) between an admissible view ray and the downward normal. The
/// tracer needs it: rays outside the cone fall back to the Donnelly map.
inline const std::string kParamMaxAngleDeg = "max_angle_deg";
inline const std::string kParamDirections = "directions";               ///< int64, as asked
inline const std::string kParamSweepDirections = "sweep_directions";    ///< int64, as swept
inline const std::string kParamMaxHalfAngleDeg = "max_half_angle_deg";  ///< double, widest patch
inline const std::string kParamSupportRadiusM = "support_radius_m";     ///< double, texels
/// The ConeBinning of the cone grids: polar bands × azimuth sectors (int64 each; 1 × 1 without
/// cone grids). The tracer needs both to pick a ray's bin.
inline const std::string kParamConeBands = "cone_bands";
inline const std::string kParamConeSectors = "cone_sectors";
/// The ConeBinning's BandSpacing (string "equal" or "grazing", direction_bins.h); absent: equal.
inline const std::string kParamConeBandSpacing = "cone_band_spacing";
/// The kParamMethod of the Donnelly map the refined map was bounded from (string).
inline const std::string kParamDonnellyMethod = "donnelly_method";

// The horizon map (kHorizonName) only.
inline const std::string kParamHorizonSectors = "sectors";             ///< int64, stored azimuths
inline const std::string kParamMinElevationDeg = "min_elevation_deg";  ///< double, degrees

// Cone grids only: which bin, and its direction patch.
inline const std::string kParamConeBin = "cone_bin";           ///< int64, = band * sectors + sector
inline const std::string kParamConeBand = "cone_band";         ///< int64
inline const std::string kParamConeSector = "cone_sector";     ///< int64
inline const std::string kParamThetaMinDeg = "theta_min_deg";  ///< double
inline const std::string kParamThetaMaxDeg = "theta_max_deg";  ///< double
inline const std::string kParamPhiMinDeg = "phi_min_deg";      ///< double
inline const std::string kParamPhiMaxDeg = "phi_max_deg";      ///< double

}  // namespace reliefdf
