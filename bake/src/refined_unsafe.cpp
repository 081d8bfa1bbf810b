#include "reliefdf/bake/refined_unsafe.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "reliefdf/runtime/direction_bins.h"
#include "reliefdf/runtime/height_pyramid.h"
#include "reliefdf/runtime/surface_hit.h"

namespace reliefdf {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// A downward direction by its polar angle and azimuth.
struct PolarDirection {
    double theta = 0, phi = 0;
    Direction d;
};

/// Rings of directions about `step` apart over theta in [0, max_angle], the boundary ring included:
/// the least free length often lies on the cone's edge.
std::vector<PolarDirection> coarse_directions(double max_angle, double step) {
    const int rings = std::max(1, int(std::ceil(max_angle / step)));
    std::vector<PolarDirection> out;
    for (int n = 1; n <= rings; ++n) {
        const double theta = max_angle * n / rings;
        const int count = std::max(3, int(std::ceil(2 * std::numbers::pi * std::sin(theta) / step)));
        for (int m = 0; m < count; ++m) {
            // Alternate rings are offset by half a step, so no azimuth is missed by every ring.
            const double phi = 2 * std::numbers::pi * (m + 0.5 * (n % 2)) / count;
            out.push_back({theta, phi, direction_from_angles(theta, phi)});
        }
    }
    return out;
}

/// The search for one voxel centre: the least free length over the admissible directions found so
/// far, its direction, and the directions that held the record before it (the starts of step 4).
class VoxelSearch {
public:
    static constexpr int kStarts = 4;

    VoxelSearch(const HeightField& field, const HeightPyramid& pyramid, double depth, double u, double v, double z)
        : field_(field), pyramid_(pyramid), depth_(depth), u_(u), v_(v), z_(z) {}

    /// The free length along p if it is below t_max and p is admissible (the way back up to the top
    /// plane is clear), else +inf. A shorter one than the best so far becomes the best.
    double walk(const PolarDirection& p, double t_max) {
        const double t = first_surface_hit_lattice(field_, depth_, u_, v_, z_, p.d, t_max, nullptr, &pyramid_);
        if (!(t < t_max)) return kInf;
        const Direction up{-p.d.x, -p.d.y, -p.d.z};
        if (std::isfinite(first_surface_hit_lattice(field_, depth_, u_, v_, z_, up, kInf, nullptr, &pyramid_))) return kInf;
        if (t < best_) {
            if (std::isfinite(best_)) {
                std::move_backward(starts_, starts_ + kStarts - 1, starts_ + kStarts);
                starts_[0] = {where_, best_};
                started_ = std::min(started_ + 1, kStarts);
            }
            best_ = t;
            where_ = p;
        }
        return t;
    }
    /// walk() bounded by the best so far.
    void offer(const PolarDirection& p) { walk(p, best_); }

    double best() const { return best_; }
    const PolarDirection& where() const { return where_; }
    struct Start {
        PolarDirection p;
        double t = kInf;
    };
    /// The best direction, then the earlier records, newest first.
    std::vector<Start> starts() const {
        std::vector<Start> out{{where_, best_}};
        out.insert(out.end(), starts_, starts_ + started_);
        return out;
    }

private:
    const HeightField& field_;
    const HeightPyramid& pyramid_;
    double depth_, u_, v_, z_;
    double best_ = kInf;
    PolarDirection where_;
    Start starts_[kStarts];
    int started_ = 0;
};

PolarDirection polar(double theta, double phi) {
    return {theta, phi, direction_from_angles(theta, phi)};
}

/// Step 4 of the header from one start: moves to the best admissible neighbour that shortens the
/// free length, halving the step when none does.
void pattern_search(VoxelSearch& search, VoxelSearch::Start at, double lower, const RefinedUnsafeOptions& o) {
    double step = o.coarse_step / 2;
    for (int moves = 0; step >= o.fine_step && moves < 400; ++moves) {
        if (search.best() - lower <= o.tolerance) return;
        // Azimuth steps cover the same arc as polar ones (a full turn at the pole).
        const double dphi = std::min(std::numbers::pi, step / std::max(std::sin(at.p.theta), 1e-3));
        VoxelSearch::Start next = at;
        for (int a = -1; a <= 1; ++a)
            for (int b = -1; b <= 1; ++b) {
                if (a == 0 && b == 0) continue;
                const PolarDirection p = polar(std::clamp(at.p.theta + a * step, 0.0, o.max_angle), at.p.phi + b * dphi);
                if (const double t = search.walk(p, next.t); t < next.t) next = {p, t};
            }
        if (next.t < at.t) at = next;
        else
            step /= 2;
    }
}

/// The Donnelly map's gradient direction at voxel (i, j, k), reversed: where its nearest surface
/// point lies. Central differences, one-sided at clamped borders.
Direction towards_nearest(const std::vector<float>& donnelly, const VolumeShape& s, WrapMode wrap, int i, int j, int k) {
    auto at = [&](long a, long b, long c) {
        const long aa = wrap_index(a, s.width, wrap), bb = wrap_index(b, s.height, wrap);
        const long cc = std::clamp(c, 0L, long(s.slices) - 1);
        return double(donnelly[s.index(int(aa), int(bb), int(cc))]);
    };
    const double gx = at(i + 1, j, k) - at(i - 1, j, k);
    const double gy = at(i, j + 1, k) - at(i, j - 1, k);
    const double gz = (at(i, j, k + 1) - at(i, j, k - 1)) / s.slice_thickness();
    const double n = std::sqrt(gx * gx + gy * gy + gz * gz);
    if (!(n > 0)) return {0, 0, 1};
    return {-gx / n, -gy / n, -gz / n};
}

}  // namespace

std::vector<float> bake_refined_unsafe(const HeightField& field, const VolumeShape& shape, const std::vector<float>& donnelly,
                                       const RefinedUnsafeOptions& o) {
    if (field.width() != shape.width || field.height() != shape.height)
        throw std::invalid_argument("bake_refined_unsafe: the height field does not match the volume");
    if (donnelly.size() != shape.voxel_count())
        throw std::invalid_argument("bake_refined_unsafe: the Donnelly map does not hold width*height*slices values");
    if (!(o.max_angle > 0 && o.max_angle < std::numbers::pi / 2))
        throw std::invalid_argument("bake_refined_unsafe: max angle must be in (0, 90) degrees");
    if (!(o.tolerance > 0) || !(o.coarse_step > 0) || !(o.fine_step > 0) || !(o.fine_step <= o.coarse_step))
        throw std::invalid_argument("bake_refined_unsafe: tolerance and steps must be positive, fine <= coarse");

    const HeightPyramid pyramid(field);
    const std::vector<PolarDirection> coarse = coarse_directions(o.max_angle, o.coarse_step);
    const double cos_max = std::cos(o.max_angle);
    std::vector<float> out(shape.voxel_count(), 0.0f);
    std::atomic<int> rows_done{0};
    const int rows = shape.height * shape.slices;

    tbb::parallel_for(tbb::blocked_range<int>(0, rows), [&](const tbb::blocked_range<int>& range) {
        for (int row = range.begin(); row != range.end(); ++row) {
            const int k = row / shape.height, j = row % shape.height;
            const double z = shape.slice_depth(k);
            for (int i = 0; i < shape.width; ++i) {
                const double surface = field.sample(i, j);  // the surface right below the centre
                if (z >= surface) continue;                 // in the solid: 0
                const double lower = donnelly[shape.index(i, j, k)];
                VoxelSearch search(field, pyramid, shape.depth_texels, i, j, z);
                search.offer(polar(0, 0));  // the vertical: always admissible
                auto settled = [&] { return search.best() - lower <= o.tolerance; };
                if (!settled()) {
                    const Direction n = towards_nearest(donnelly, shape, field.wrap(), i, j, k);
                    if (n.z >= cos_max) search.offer({polar_angle(n), azimuth(n), n});
                }
                for (std::size_t c = 0; c < coarse.size() && !settled(); ++c) search.offer(coarse[c]);
                if (!settled())
                    for (const VoxelSearch::Start& start : search.starts()) pattern_search(search, start, lower, o);
                out[shape.index(i, j, k)] = float(search.best());
            }
            if (o.progress) o.progress(++rows_done, rows);
        }
    });
    return out;
}

}  // namespace reliefdf
