#include "reliefdf/bake/refined_distance.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "reliefdf/bake/donnelly_distance.h"

namespace reliefdf {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

/// Distance from every voxel centre *inside* the solid to the open air (0 in air): the Donnelly
/// bake of the mirrored relief. Mirroring z -> R - z and depth -> R - depth turns the air
/// {z < depth} into the solid {z' > depth'} of the mirrored field (its floor z' >= R being the
/// space above the top plane), and maps slice k onto slice D-1-k. A lower bound, as the bake is.
std::vector<float> bake_interior_distance(const HeightField& field, const VolumeShape& shape) {
    std::vector<float> mirrored_depth(field.depths().size());
    std::transform(field.depths().begin(), field.depths().end(), mirrored_depth.begin(),
                   [R = float(shape.depth_texels)](float d) { return std::max(0.0f, R - d); });
    const HeightField mirrored(field.width(), field.height(), std::move(mirrored_depth), field.wrap());
    DonnellyOptions options;
    options.lateral_subdivision = 1;  // reachability only needs a lower bound; coarse is enough
    const std::vector<float> flipped = bake_donnelly(mirrored, shape, options);
    std::vector<float> interior(flipped.size());
    const std::size_t slice = std::size_t(shape.width) * shape.height;
    for (int k = 0; k < shape.slices; ++k)
        std::copy_n(flipped.begin() + std::ptrdiff_t(slice * (shape.slices - 1 - k)), slice,
                    interior.begin() + std::ptrdiff_t(slice * k));
    return interior;
}

/// Levels of the cross-section clearance: the slice centres, then just above the floor.
std::vector<double> clearance_levels(const VolumeShape& shape) {
    std::vector<double> levels;
    for (int k = 0; k < shape.slices; ++k) levels.push_back(shape.slice_depth(k));
    // Not at the floor itself: the stretched bake would see a floor at depth R within 1/stretch.
    levels.push_back(shape.depth_texels - 0.25 * shape.slice_thickness());
    return levels;
}

/// Horizontal clearance per level z: a lower bound of the horizontal distance from each voxel
/// column to the cross-section {x : depth(x) <= z} of the solid (levels from clearance_levels,
/// (D+1) W H floats, level-major). It is the Donnelly bake of the relief stretched by kStretch in
/// depth: that distance, sqrt(|p - x|^2 + s^2 max(0, depth(x) - z)^2) minimised over x, never
/// exceeds the horizontal distance to the cross-section, and tends to it as the stretch grows.
/// Cross-sections grow with z, so the level at or below a depth bounds every shallower depth.
std::vector<float> bake_cross_section_clearance(const HeightField& field, const VolumeShape& shape) {
    constexpr double kStretch = 100;
    std::vector<float> stretched(field.depths().size());
    std::transform(field.depths().begin(), field.depths().end(), stretched.begin(),
                   [](float d) { return float(d * kStretch); });
    const HeightField tall(field.width(), field.height(), std::move(stretched), field.wrap());
    DonnellyOptions options;
    options.lateral_subdivision = 1;
    VolumeShape deep = shape;
    deep.depth_texels *= kStretch;
    std::vector<float> out = bake_donnelly(tall, deep, options);
    // One more level just above the floor: a one-slice shape whose slice centre sits there.
    const VolumeShape floor{shape.width, shape.height, 1, 2 * kStretch * clearance_levels(shape).back()};
    const std::vector<float> last = bake_donnelly(tall, floor, options);
    out.insert(out.end(), last.begin(), last.end());
    return out;
}

/// The support of one lookup (see the header): the radii rho_0 = 0 < ... < rho_count at which the
/// ball bound is evaluated, so that for |Q - v| in [rho_i, rho_i+1] the stored value is at most
/// r(Q) + |v - Q| - margin wherever it is at most tau(rho_i+1) + rho_i - margin; and the groups of
/// the cross-section test, whose intervals are built for the ball of the group's radius (each
/// radius belongs to the smallest group whose ball contains it).
///  - Trilinear: a blend at Q reads the cells around v, all within M = 2m, and costs m (Jensen):
///    four radii up to M, margin m, groups of radius M/2 (rho_1, rho_2) and M (rho_3, rho_4).
///  - Nearest: a lookup at Q reads v only for Q in v's own cell, all within m, and costs nothing:
///    the one radius m, margin 0, one group of radius m.
struct SupportRadii {
    static constexpr int kMaxRadii = 4, kMaxGroups = 2;
    int count = 0;
    float radius[kMaxRadii + 1] = {};
    float margin = 0;
    int groups = 0;
    double group_radius[kMaxGroups] = {};
    int group_of[kMaxRadii] = {};  ///< the group of radius[r + 1]

    /// `m`: half a voxel diagonal, rounded up.
    SupportRadii(Lookup lookup, float m) {
        if (lookup == Lookup::Nearest) {
            count = 1;
            radius[1] = m;
            groups = 1;
            group_radius[0] = m;
            return;
        }
        count = kMaxRadii;
        for (int r = 0; r <= count; ++r) radius[r] = 2 * m * float(r) / float(count);
        margin = m;
        groups = kMaxGroups;
        const double half = radius[count] / 2;
        for (int g = 0; g < groups; ++g) group_radius[g] = 2 * half * (g + 1) / groups;
        for (int r = 0; r < count; ++r) group_of[r] = (r * groups) / count;
    }
    float largest() const { return radius[count]; }
};

/// One sweep patch: its central lines, one per lattice point of the top plane, snapped to the
/// nearest voxel column on every slice. On slice k the line through lattice point (a, b) passes
/// (a, b) + z_k (sx, sy); the voxel column nearest to it is (a, b) + shift[k], offset[k] away (the
/// same offset for every line, which is why each slice maps lines to voxels one-to-one).
struct CentralLines {
    std::vector<long> shift_x, shift_y;
    std::vector<float> offset;
    std::vector<float> arc;  ///< arc length from the top plane; arc[D] is the floor z = R
    float spread = 0;        ///< 2 sin(half_angle / 2): tube growth per unit length
    long first_a = 0, last_a = 0, first_b = 0, last_b = 0;

    /// The line cut into intervals, for the cross-section test of one support-radius group: an
    /// interval is at most one texel long horizontally and lies between two slice samples and
    /// between two clearance levels of the deepest point a ray of the patch from the group's ball
    /// can reach. Interval q of slice k (first[k] <= q < first[k+1]) covers arc [start, end]; its
    /// midpoint is nearest to column (a, b) + (dx, dy); `level` is the clearance level at or below
    /// that deepest point at `end` (-1: none, the ray may be at the floor); `penalty` = offset of the
    /// midpoint + half the horizontal length + spread * end.
    struct Interval {
        float start;
        int level;
        long dx, dy;
        float penalty;
    };
    struct Intervals {
        std::vector<Interval> list;
        std::vector<int> first;
    };
    static constexpr int kGroups = SupportRadii::kMaxGroups;
    Intervals groups[kGroups];
    int group_count = 0;  ///< groups in use (SupportRadii::groups)

    CentralLines(const DirectionPatch& patch, const VolumeShape& shape, WrapMode wrap, const SupportRadii& support)
        : group_count(support.groups) {
        const int D = shape.slices;
        const double sx = patch.centre.x / patch.centre.z, sy = patch.centre.y / patch.centre.z;
        shift_x.resize(D);
        shift_y.resize(D);
        offset.resize(D);
        arc.resize(D + 1);
        for (int k = 0; k < D; ++k) {
            const double z = shape.slice_depth(k), ox = z * sx, oy = z * sy;
            shift_x[k] = std::lround(ox);
            shift_y[k] = std::lround(oy);
            // Rounded up a little so float arithmetic downstream stays on the safe side.
            offset[k] = float(std::hypot(ox - double(shift_x[k]), oy - double(shift_y[k]))) * (1 + 1e-6f) + 1e-6f;
            arc[k] = float(z / patch.centre.z);
        }
        arc[D] = float(shape.depth_texels / patch.centre.z);
        spread = float(2 * std::sin(0.5 * patch.half_angle)) * (1 + 1e-6f);
        // Deepest a ray of the patch gets per unit arc: the steepest direction's z.
        const double descent = std::max(patch.centre.z, std::cos(patch.theta0));
        const double horizontal = std::hypot(patch.centre.x, patch.centre.y);
        const std::vector<double> levels = clearance_levels(shape);
        for (int g = 0; g < group_count; ++g) {
            const double rho = support.group_radius[g];
            Intervals& out = groups[g];
            out.first.resize(D + 1);
            for (int k = 0; k < D; ++k) {
                out.first[k] = int(out.list.size());
                // Cut points: every texel of horizontal travel, and where the deepest point crosses a level.
                const double s0 = arc[k], s1 = arc[k + 1];
                std::vector<double> cuts{s0, s1};
                const int n = int(std::ceil(horizontal * (s1 - s0)));
                for (int q = 1; q < n; ++q) cuts.push_back(s0 + (s1 - s0) * q / n);
                for (double level : levels) {
                    const double at = (level - rho) / descent;
                    if (at > s0 && at < s1) cuts.push_back(at);
                }
                std::sort(cuts.begin(), cuts.end());
                for (std::size_t c = 0; c + 1 < cuts.size(); ++c) {
                    const double a0 = cuts[c], a1 = cuts[c + 1], mid = 0.5 * (a0 + a1);
                    if (!(a1 > a0)) continue;
                    const double mx = mid * patch.centre.x, my = mid * patch.centre.y;
                    const long dx = std::lround(mx), dy = std::lround(my);
                    const double deepest = a1 * descent + rho;
                    const int level = int(std::lower_bound(levels.begin(), levels.end(), deepest) - levels.begin());
                    const double penalty = std::hypot(mx - double(dx), my - double(dy)) + 0.5 * horizontal * (a1 - a0) +
                                           double(spread) * a1;
                    out.list.push_back({float(a0), level <= D ? level : -1, dx, dy, float(penalty * (1 + 1e-6) + 1e-6)});
                }
            }
            out.first[D] = int(out.list.size());
        }
        if (wrap == WrapMode::Repeat) {
            for (Intervals& group : groups)
                for (Interval& q : group.list) {
                    q.dx = wrap_periodic(q.dx, shape.width);
                    q.dy = wrap_periodic(q.dy, shape.height);
                }
            // Every line index modulo the tile; fold the shifts into [0, n) once.
            for (int k = 0; k < D; ++k) {
                shift_x[k] = wrap_periodic(shift_x[k], shape.width);
                shift_y[k] = wrap_periodic(shift_y[k], shape.height);
            }
            first_a = first_b = 0;
            last_a = shape.width - 1;
            last_b = shape.height - 1;
        } else {
            // Clamp: enough lines that every voxel of every slice lies on one.
            first_a = -*std::max_element(shift_x.begin(), shift_x.end());
            last_a = shape.width - 1 - *std::min_element(shift_x.begin(), shift_x.end());
            first_b = -*std::max_element(shift_y.begin(), shift_y.end());
            last_b = shape.height - 1 - *std::min_element(shift_y.begin(), shift_y.end());
        }
    }
};

/// Distance to the solid and to the air at one voxel, side by side (one cache line per lookup).
struct Clearances {
    float outside;  ///< Donnelly: to the solid
    float inside;   ///< interior: to the air
};

struct SweepInputs {
    const VolumeShape& shape;
    WrapMode wrap;
    const std::vector<Clearances>& clearances;
    const std::vector<float>& cross_section;  ///< bake_cross_section_clearance
    const SupportRadii& support;
    /// m - margin: a voxel is settled once acc <= donnelly - settle (then the stored value is
    /// donnelly - m whatever later patches add; see bake_refined).
    float settle;
};

/// A monotone stack of (index, threshold) entries, thresholds increasing towards the top: a push
/// first pops every entry whose threshold is at least the new one.
struct ThresholdStack {
    std::vector<int> index;
    std::vector<float> threshold;
    int size = 0;

    ThresholdStack() = default;
    explicit ThresholdStack(std::size_t capacity) : index(capacity), threshold(capacity) {}

    void reset(int bottom_index, float bottom_threshold) {
        index[0] = bottom_index;
        threshold[0] = bottom_threshold;
        size = 1;
    }
    void push(int i, float h) {
        while (size > 0 && threshold[size - 1] >= h) --size;
        index[size] = i;
        threshold[size] = h;
        ++size;
    }
    /// Position of the last of threshold[0..count) that is <= c, given threshold[0] <= c: a binary
    /// search for the first query on a stack, a scan down from the previous answer for the next
    /// (smaller c, usually close by).
    int topmost_at_most(int count, float c, bool first) const {
        const float* h = threshold.data();
        if (first) return std::max(0, int(std::upper_bound(h, h + count, c) - h) - 1);
        int p = count - 1;
        while (p > 0 && h[p] > c) --p;
        return p;
    }
};

/// Per-thread scratch for one central line, handed from pass to pass (see sweep_patch).
struct LineScratch {
    // Written by ReachabilityPass, one entry per slice; FreeLengthPass adds the floor sample g[D].
    std::vector<float> g;             ///< lower bound of distance - spread * arc at each sample
    std::vector<long> voxel;          ///< voxel index per slice, -1 outside the tile (clamp)
    std::vector<float> clearance;     ///< tube radius below which every ray of the patch is blocked above
    std::vector<unsigned char> open;  ///< the voxel's value can still change
    // Filled by FreeLengthPass, from the floor up.
    ThresholdStack segments;  ///< segment thresholds, the deepest segment at the bottom
    /// Per support-radius group of CentralLines: `value` and `end` from CrossSectionPass, the stack
    /// from FreeLengthPass.
    struct Cross {
        std::vector<float> value;  ///< per interval: horizontal clearance - penalty
        int end = 0;               ///< one past the last interval that can matter for this line
        ThresholdStack intervals;  ///< monotone stack of intervals by value
    };
    Cross cross[CentralLines::kGroups];

    LineScratch(int D, const CentralLines& lines)
        : g(D + 1), voxel(D), clearance(D), open(D), segments(D + 2) {
        for (int grp = 0; grp < CentralLines::kGroups; ++grp) {
            const std::size_t count = lines.groups[grp].list.size();
            cross[grp].value.resize(count);
            cross[grp].intervals = ThresholdStack(count + 1);
        }
    }
};

/// Pass 1, top-down along one central line: can a ray of the patch reach the rho-ball around the
/// voxel on slice k? A sample p_j above, at arc distance t back along the central line, blocks all
/// of them when its interior distance exceeds the tube radius there:
///     interior(p_j) > rho + offset_k + alpha t,  t = arc_k - arc_j.
/// The running maximum of interior(p_j) + alpha arc_j decides that for all j <= k: every rho below
/// `clearance[k]` is proven blocked. The pass also gathers the samples g of the distance field for
/// FreeLengthPass and marks the voxels whose value can still change (`open`). It reads acc only at
/// the line's own voxels.
struct ReachabilityPass {
    const VolumeShape& shape;
    bool repeat;
    const CentralLines& lines;
    const std::vector<Clearances>& clearances;
    const std::vector<float>& acc;
    float alpha;           ///< tube growth per unit arc (CentralLines::spread)
    float largest_radius;  ///< SupportRadii::largest(): a voxel blocked for it gets nothing from the patch
    float settle;          ///< SweepInputs::settle

    /// Fills scratch.voxel, g, clearance and open for the line through lattice point (a, b);
    /// returns the shallowest open slice, or D when no voxel of the line can change.
    int operator()(long a, long b, LineScratch& s) const {
        const int D = shape.slices;
        float best = -kInf;
        int top = D;
        for (int k = 0; k < D; ++k) {
            long i = a + lines.shift_x[k], j = b + lines.shift_y[k];
            if (repeat) {
                i = wrap_periodic(i, shape.width);
                j = wrap_periodic(j, shape.height);
            } else if (i < 0 || j < 0 || i >= shape.width || j >= shape.height) {
                s.voxel[k] = -1;
                s.open[k] = 0;
                s.g[k] = -kInf;  // unknown: no free space may be assumed there
                continue;
            }
            const long v = long(shape.index(int(i), int(j), k));
            const Clearances c = clearances[std::size_t(v)];
            s.voxel[k] = v;
            // Both fields are 1-Lipschitz: at the line point, offset_k away, they are at least the
            // voxel value minus offset_k.
            s.g[k] = c.outside - lines.offset[k] - alpha * lines.arc[k];
            best = std::max(best, c.inside - lines.offset[k] + alpha * lines.arc[k]);
            s.clearance[k] = best - (lines.offset[k] + alpha * lines.arc[k]);
            // Once acc <= donnelly - settle the stored value is donnelly - m whatever comes later; a voxel
            // blocked for the largest radius gets nothing from this patch. Voxels whose centre is in
            // the solid (donnelly 0) keep donnelly - m = -m: lowering a value is always safe, and
            // bounds there could only be small positive numbers.
            s.open[k] = c.outside > 0 && acc[std::size_t(v)] > c.outside - settle && !(s.clearance[k] > largest_radius);
            if (s.open[k] && top == D) top = k;
        }
        return top;
    }
};

/// Pass 2, the cross-section test per interval of one central line: every ray of the patch from the
/// rho-ball stays horizontally within rho + offset_k + alpha (end - arc_k) + penalty of the
/// interval's column and above its level, so it is free there while the clearance exceeds that.
/// Queries start at `top` or below, and the first interval that reaches the floor level (-inf; the
/// last one always does) hides everything deeper: only [first[top], end) matter, and interval
/// end - 1 sits at the bottom of every stack.
struct CrossSectionPass {
    const VolumeShape& shape;
    bool repeat;
    const CentralLines& lines;
    const std::vector<float>& cross_section;  ///< bake_cross_section_clearance, level-major

    /// Fills scratch.cross[group].value and end for the line through lattice point (a, b), and puts
    /// the sentinel at the bottom of each group's interval stack.
    void operator()(long a, long b, int top, LineScratch& s) const {
        const std::size_t plane = std::size_t(shape.width) * std::size_t(shape.height);
        for (int grp = 0; grp < lines.group_count; ++grp) {
            const std::vector<CentralLines::Interval>& list = lines.groups[grp].list;
            LineScratch::Cross& cs = s.cross[grp];
            int end = int(list.size());
            for (int q = lines.groups[grp].first[top]; q < end; ++q) {
                const CentralLines::Interval& iv = list[q];
                long i = a + iv.dx, j = b + iv.dy;
                if (repeat) {
                    i = wrap_periodic(i, shape.width);
                    j = wrap_periodic(j, shape.height);
                } else if (i < 0 || j < 0 || i >= shape.width || j >= shape.height) {
                    cs.value[q] = -kInf;  // unknown; deeper intervals may be back in the tile
                    continue;
                }
                if (iv.level < 0) {  // and so are all deeper ones: the reachable depth only grows
                    cs.value[q] = -kInf;
                    end = q + 1;
                    break;
                }
                cs.value[q] =
                    cross_section[std::size_t(iv.level) * plane + std::size_t(j) * std::size_t(shape.width) + std::size_t(i)] -
                    iv.penalty;
            }
            cs.end = end;
            // The sentinel: a query below it gets a negative (useless) cross-section bound.
            cs.intervals.reset(end - 1, -kInf);
        }
    }
};

/// Pass 3, bottom-up along one central line: the free length each open voxel gets from the patch,
/// lowered into acc. Segment j spans samples j, j+1. On it g >= max(g_j - L x, g_j+1 - L (len - x)),
/// so a ray whose tube radius at arc a0 is c + alpha * a0 can first hit the solid in segment j only
/// if c >= h_j = max(max(g_j, g_j+1) - L len, (g_j + g_j+1 - L len) / 2), and not before
/// x = (g_j - c) / L. The floor sample is a segment of length 0. The segment thresholds and the
/// cross-section values of CrossSectionPass are kept on monotone stacks, so the first possible hit
/// below a voxel is a search on each. Each voxel lies on exactly one central line of the patch, so
/// lines write disjoint entries of acc and run in parallel.
struct FreeLengthPass {
    const CentralLines& lines;
    const SupportRadii& support;
    float alpha;      ///< tube growth per unit arc (CentralLines::spread)
    float lipschitz;  ///< g is (1 + alpha)-Lipschitz in arc length
    std::vector<float>& acc;

    /// Lowers acc at the open voxels of the line, from the deepest slice up to `top`.
    void operator()(int top, LineScratch& s) const {
        const int D = int(lines.offset.size());
        s.g[D] = -alpha * lines.arc[D];  // the floor is solid
        s.segments.reset(D, s.g[D]);
        for (int k = D - 1; k >= top; --k) {
            push_segment(k, s);
            push_intervals(k, s);
            if (!s.open[k]) continue;
            float& out = acc[std::size_t(s.voxel[k])];
            out = std::min(out, bound_at(k, s));
        }
    }

    /// Pushes segment k (samples k, k+1). A deeper segment with a threshold >= h can never be the
    /// first hit for queries from k or above: h is met first.
    void push_segment(int k, LineScratch& s) const {
        const float g0 = s.g[k], g1 = s.g[k + 1];
        const float reach = lipschitz * (lines.arc[k + 1] - lines.arc[k]);
        s.segments.push(k, std::max(std::max(g0, g1) - reach, 0.5f * (g0 + g1 - reach)));
    }

    /// Pushes the intervals of slice k that can matter (below end - 1, the stack's sentinel), the
    /// same way: an interval with a larger value can never be the first blocked for queries above.
    void push_intervals(int k, LineScratch& s) const {
        for (int grp = 0; grp < lines.group_count; ++grp) {
            LineScratch::Cross& cs = s.cross[grp];
            const std::vector<int>& first = lines.groups[grp].first;
            for (int q = std::min(first[k + 1], cs.end - 1) - 1; q >= first[k]; --q)
                cs.intervals.push(q, cs.value[q]);
        }
    }

    /// min over the radii not proven blocked of tau(rho_i+1) + rho_i for the voxel on slice k.
    /// The first segment at or below k with h <= c is the topmost such stack entry; the floor entry
    /// (h <= g_D <= c) guarantees one. Smaller radii hit no earlier, so each search stays below the
    /// previous answer; a radius proven blocked blocks all smaller. The same for the intervals: the
    /// topmost with clearance - penalty <= c is the first that may hold a hit (the last interval
    /// reaches the floor, so one exists).
    float bound_at(int k, const LineScratch& s) const {
        const float arc = lines.arc[k];
        float result = kInf;
        int limit = s.segments.size;
        int limit_cross[CentralLines::kGroups];
        for (int grp = 0; grp < lines.group_count; ++grp) limit_cross[grp] = s.cross[grp].intervals.size;
        const float* radius = support.radius;
        for (int r = support.count - 1; r >= 0; --r) {
            const float rho = radius[r + 1];
            if (s.clearance[k] > rho) break;
            const float c = rho + lines.offset[k] - alpha * arc;
            const int p = s.segments.topmost_at_most(limit, c, r == support.count - 1);
            limit = p + 1;
            const int seg = s.segments.index[p];
            const float tau_ball = lines.arc[seg] + std::max(0.0f, (s.g[seg] - c) / lipschitz) - arc;
            const int grp = support.group_of[r];
            const ThresholdStack& intervals = s.cross[grp].intervals;
            const int pc = intervals.topmost_at_most(limit_cross[grp], c, limit_cross[grp] == intervals.size);
            limit_cross[grp] = pc + 1;
            const float tau_cross = lines.groups[grp].list[std::size_t(intervals.index[pc])].start - arc;
            result = std::min(result, std::max(tau_ball, tau_cross) + radius[r]);
        }
        return result;
    }
};

/// Sweeps one patch: lowers acc[v] to min over i of tau_i + rho_i, where tau_i is a free length that
/// every ray of the patch from the rho_i+1-ball around v has, unless all of them are proven blocked.
/// Each central line runs the three passes in turn; a line without open voxels stops after the first.
void sweep_patch(const DirectionPatch& patch, const SweepInputs& in, std::vector<float>& acc) {
    const VolumeShape& shape = in.shape;
    const CentralLines lines(patch, shape, in.wrap, in.support);
    const bool repeat = in.wrap == WrapMode::Repeat;
    const float alpha = lines.spread;
    const ReachabilityPass reachability{shape, repeat, lines, in.clearances, acc, alpha, in.support.largest(), in.settle};
    const CrossSectionPass cross_sections{shape, repeat, lines, in.cross_section};
    const FreeLengthPass free_lengths{lines, in.support, alpha, 1 + alpha, acc};

    tbb::parallel_for(tbb::blocked_range<long>(lines.first_b, lines.last_b + 1), [&](const tbb::blocked_range<long>& rows) {
        LineScratch scratch(shape.slices, lines);
        for (long b = rows.begin(); b != rows.end(); ++b)
            for (long a = lines.first_a; a <= lines.last_a; ++a) {
                const int top = reachability(a, b, scratch);
                if (top == shape.slices) continue;
                cross_sections(a, b, top, scratch);
                free_lengths(top, scratch);
            }
    });
}

/// The patches of one bin, steepest first and then each farthest (in angle) from all before it: a
/// coarse covering of the directions early lets most voxels settle (acc <= donnelly) after a few
/// patches, and settled voxels are skipped (`open` in ReachabilityPass).
std::vector<std::size_t> spread_out_order(const SweepDirections& sweep, int bin) {
    std::vector<std::size_t> todo;
    for (std::size_t p = 0; p < sweep.patches.size(); ++p)
        if (sweep.patch_bin[p] == bin) todo.push_back(p);
    std::vector<std::size_t> order;
    std::vector<double> nearest(todo.size(), 1e9);
    auto angle = [&](std::size_t a, std::size_t b) {
        const Direction &u = sweep.patches[a].centre, &w = sweep.patches[b].centre;
        return std::acos(std::clamp(u.x * w.x + u.y * w.y + u.z * w.z, -1.0, 1.0));
    };
    std::size_t next = 0;
    for (std::size_t i = 1; i < todo.size(); ++i)
        if (sweep.patches[todo[i]].centre.z > sweep.patches[todo[next]].centre.z) next = i;
    while (order.size() < todo.size()) {
        order.push_back(todo[next]);
        nearest[next] = -1;
        std::size_t best = next;
        for (std::size_t i = 0; i < todo.size(); ++i) {
            if (nearest[i] < 0) continue;
            nearest[i] = std::min(nearest[i], angle(todo[i], todo[next]));
            if (best == next || nearest[i] > nearest[best]) best = i;
        }
        next = best;
    }
    return order;
}

}  // namespace

RefinedMaps bake_refined(const HeightField& field, const VolumeShape& shape, const std::vector<float>& donnelly,
                         const RefinedOptions& options) {
    const ConeBinning& binning = options.binning;
    if (shape.width != field.width() || shape.height != field.height() || shape.slices < 1 || !(shape.depth_texels > 0))
        throw std::invalid_argument("bake_refined: shape does not match the height field");
    if (donnelly.size() != shape.voxel_count()) throw std::invalid_argument("bake_refined: Donnelly map has the wrong size");
    if (!(binning.max_angle > 0 && binning.max_angle < 1.5707) || binning.bands < 1 || binning.sectors < 1)
        throw std::invalid_argument("bake_refined: max angle must be in (0, 90) degrees and bins >= 1");
    if (options.directions < 1) throw std::invalid_argument("bake_refined: directions must be >= 1");

    const float m = float(shape.half_voxel_diagonal() * (1 + 1e-6));
    std::vector<Clearances> clearances(shape.voxel_count());
    {
        const std::vector<float> interior = bake_interior_distance(field, shape);
        for (std::size_t v = 0; v < clearances.size(); ++v) clearances[v] = {donnelly[v], interior[v]};
    }
    const SweepDirections sweep = make_sweep_directions(binning, options.directions);
    const std::vector<float> cross_section = bake_cross_section_clearance(field, shape);
    const SupportRadii support(options.lookup, m);
    // Settled at acc <= donnelly - (m - margin): then acc - margin <= donnelly - m in float too
    // (margin m: subtracting the same m keeps the order; margin 0: the very expression below).
    const SweepInputs inputs{shape, field.wrap(), clearances, cross_section, support, m - support.margin};

    RefinedMaps out;
    out.sweep_directions = int(sweep.patches.size());
    out.max_half_angle = sweep.max_half_angle();
    out.support_radius_m = m;
    const std::size_t N = shape.voxel_count();
    std::vector<float> acc(N);
    std::atomic<int> done{0};
    for (int bin = 0; bin < binning.count(); ++bin) {
        std::fill(acc.begin(), acc.end(), kInf);
        for (const std::size_t p : spread_out_order(sweep, bin)) {
            sweep_patch(sweep.patches[p], inputs, acc);
            const int n = ++done;
            if (options.progress) options.progress(n, out.sweep_directions);
        }
        // No free path from inside the volume is longer than the way to the floor; the cap only
        // lowers values (always safe) and keeps voxels no ray of the bin reaches finite.
        const float longest = float(shape.depth_texels / std::cos(binning.bin(bin).theta1));
        std::vector<float> g(N);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, N), [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t v = r.begin(); v != r.end(); ++v)
                // acc = inf: every ray of the bin is proven blocked within M of v, so no reachable
                // lookup of this bin blends v in; store the plain floor there.
                g[v] = std::isinf(acc[v]) ? donnelly[v] - m
                                          : std::max(donnelly[v] - m, std::min(acc[v] - support.margin, longest));
        });
        if (binning.count() == 1) {
            out.refined = std::move(g);
        } else {
            // max distributes over min: the whole-cone map is the minimum of the bin maps.
            if (out.refined.empty()) out.refined.assign(N, kInf);
            for (std::size_t v = 0; v < N; ++v) out.refined[v] = std::min(out.refined[v], g[v]);
            out.cones.push_back(std::move(g));
        }
    }
    return out;
}

}  // namespace reliefdf
