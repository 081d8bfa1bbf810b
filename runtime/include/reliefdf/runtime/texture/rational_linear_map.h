#pragma once
/// @file rational_linear_map.h
/// @brief Perspective-correct texture coordinates: the rational-linear map from screen to the
/// relief's top plane (P. Heckbert, "Fundamentals of Texture Mapping and Image Warping", UC Berkeley
/// 1989, section 2.2.3 "Perspective"), evaluated per pixel in closed form or sequentially along a
/// scanline, with the screen derivatives anisotropic filters need computed iteratively (Romanyuk &
/// Dudnyk 2017; /work/shared/paper/NOTES.md items 1, 3 and 4, errata applied).
///
/// **Screen space**: continuous pixel coordinates (x, y) of an image; pixel (i, j) covers
/// [i, i+1) x [j, j+1) with its centre at (i + 0.5, j + 0.5), row 0 at the top.
/// **Top plane**: the relief's z = 0 plane in texel space (ray.h), where a view ray enters it. Its
/// coordinates are called u (texel x) and v (texel y) below, as the paper's texture coordinates.
///
/// A pinhole camera sends the ray through screen point (x, y) along a direction linear in x and y,
/// so the ray's entry into a plane is a ratio of linear functions (a projective map):
///
///     u = (A1·x + B1·y + C1) / q,   v = (A2·x + B2·y + C2) / q,   q = D·x + E·y + F.
///
/// TileCamera::screen_to_top_plane builds one; q > 0 exactly where the ray goes down into the relief.
///
/// Everything here is inline (a rasterizer calls it per pixel) and does not allocate.

namespace reliefdf {

/// A point of the top plane, texels (u = x, v = y).
struct TopPlanePoint {
    double x = 0, y = 0;
};

/// How the top-plane point moves with the screen point: (ux, vx) along screen x, (uy, vy) along
/// screen y. Holds either forward differences over one pixel, u(x+1, y) − u(x, y) etc. (what a GPU
/// gets from a 2x2 pixel quad; the paper's "derivatives"), or the analytic partial derivatives
/// ∂u/∂x etc. (RationalLinearMap::jacobian); each function says which.
struct ScreenDerivatives {
    double ux = 0, vx = 0, uy = 0, vy = 0;
};

/// Where a pixel lands on the top plane and its forward differences.
struct MappedPixel {
    TopPlanePoint point;
    ScreenDerivatives differences;
};

/// The numerators of the forward differences, linear in the screen coordinates (NOTES.md item 3;
/// Heckbert 1989 for the map). With W_u = A1·x + B1·y + C1 and q(x, y) = D·x + E·y + F,
///
///     u(x+1, y) − u(x, y) = [(A1·E − B1·D)·y + (A1·F − C1·D)] / [q(x, y)·q(x+1, y)]
///     u(x, y+1) − u(x, y) = [(B1·D − A1·E)·x + (B1·F − C1·E)] / [q(x, y)·q(x, y+1)]
///
/// (the x terms cancel in the first numerator, the y terms in the second), and likewise for v with
/// A2, B2, C2. The paper prints one denominator q(x, y)·q(x+1, y) for all four; the y-differences
/// have q(x, y)·q(x, y+1) (erratum). The partial derivatives have the same numerators over q(x, y)².
/// Along a scanline the x-difference numerators are constant and the y-difference ones change by a
/// constant per pixel: the paper's increments M, N (per row) and O = −M, P = −N (per pixel).
struct DifferenceNumerators {
    double m = 0, n = 0;             ///< M = A1·E − B1·D, N = A2·E − B2·D: change of the x-difference numerators per unit y
    double ux0 = 0, vx0 = 0;         ///< x-difference numerators at y = 0: A1·F − C1·D, A2·F − C2·D
    double uy0 = 0, vy0 = 0;         ///< y-difference numerators at x = 0: B1·F − C1·E, B2·F − C2·E
    double o() const { return -m; }  ///< O: change of the u y-difference numerator per unit x
    double p() const { return -n; }  ///< P: change of the v y-difference numerator per unit x

    double ux_at(double screen_y) const { return m * screen_y + ux0; }
    double vx_at(double screen_y) const { return n * screen_y + vx0; }
    double uy_at(double screen_x) const { return o() * screen_x + uy0; }
    double vy_at(double screen_x) const { return p() * screen_x + vy0; }
};

/// Heckbert's rational-linear (projective) map from screen space to the top plane:
/// u = (a1·x + b1·y + c1) / q, v = (a2·x + b2·y + c2) / q, q = d·x + e·y + f.
/// @note Only points with q ≠ 0 have an image; for a camera map, q > 0 where the view ray goes
/// down into the relief and q ≤ 0 at and above the horizon (the "image" there is where the ray's
/// line meets the plane behind the eye). Callers check denominator() first.
struct RationalLinearMap {
    double a1 = 0, b1 = 0, c1 = 0;  ///< numerator of u
    double a2 = 0, b2 = 0, c2 = 0;  ///< numerator of v
    double d = 0, e = 0, f = 1;     ///< the shared denominator q

    /// q(x, y) = d·x + e·y + f at screen point (x, y).
    double denominator(double screen_x, double screen_y) const { return d * screen_x + e * screen_y + f; }

    /// @brief The top-plane point of screen point (x, y) in closed form (the paper's "parallel"
    /// evaluation: every pixel on its own): three linear forms, one reciprocal, two products.
    /// @param screen_x, screen_y continuous screen coordinates (pixel centres at i + 0.5).
    /// @note 8 multiplications, 6 additions, 1 division. q must not be 0.
    TopPlanePoint evaluate(double screen_x, double screen_y) const {
        const double wu = a1 * screen_x + b1 * screen_y + c1, wv = a2 * screen_x + b2 * screen_y + c2;
        const double inv_q = 1.0 / denominator(screen_x, screen_y);
        return {wu * inv_q, wv * inv_q};
    }

    /// The numerators of the forward differences and of the Jacobian (see DifferenceNumerators).
    DifferenceNumerators difference_numerators() const {
        return {.m = a1 * e - b1 * d, .n = a2 * e - b2 * d, .ux0 = a1 * f - c1 * d, .vx0 = a2 * f - c2 * d, .uy0 = b1 * f - c1 * e, .vy0 = b2 * f - c2 * e};
    }

    /// @brief The analytic Jacobian ∂(u, v)/∂(x, y) at screen point (x, y): ux = ∂u/∂x, vx = ∂v/∂x,
    /// uy = ∂u/∂y, vy = ∂v/∂y, texels per pixel. The forward differences' numerators over q(x, y)²
    /// (by the quotient rule: ∂u/∂x = (a1·q − W_u·d) / q², whose x terms cancel).
    /// @note The forward difference over a pixel is this at a point in between (mean value
    /// theorem), so they differ by about half the second derivative.
    ScreenDerivatives jacobian(double screen_x, double screen_y) const {
        const DifferenceNumerators k = difference_numerators();
        const double inv_q = 1.0 / denominator(screen_x, screen_y), inv_q2 = inv_q * inv_q;
        return {k.ux_at(screen_y) * inv_q2, k.vx_at(screen_y) * inv_q2, k.uy_at(screen_x) * inv_q2,
                k.vy_at(screen_x) * inv_q2};
    }
};

/// @brief The reference for a pixel: the map at (x, y) and its forward differences by evaluating it
/// three times, at (x, y), (x+1, y) and (x, y+1), and subtracting.
/// @note 24 multiplications, 24 additions/subtractions (18 in the three evaluations, 2 to form x+1
/// and y+1, 4 differences), 3 divisions. The differences lose the digits u and u(x+1, y) share
/// (cancellation): absolute error about an ulp of |u|, not of the difference.
inline MappedPixel map_pixel_direct(const RationalLinearMap& map, double screen_x, double screen_y) {
    const TopPlanePoint at = map.evaluate(screen_x, screen_y);
    const TopPlanePoint right = map.evaluate(screen_x + 1, screen_y), below = map.evaluate(screen_x, screen_y + 1);
    return {at, {right.x - at.x, right.y - at.y, below.x - at.x, below.y - at.y}};
}

/// The forward differences of `map` at screen point (x, y) by three evaluations (map_pixel_direct).
inline ScreenDerivatives forward_differences_direct(const RationalLinearMap& map, double screen_x, double screen_y) {
    return map_pixel_direct(map, screen_x, screen_y).differences;
}

/// @brief Walks one scanline pixel by pixel, keeping the map's numerators and denominator and the
/// difference numerators up to date by additions only (the paper's "sequential" evaluation and its
/// iterative derivatives, NOTES.md items 1 and 3, with the y-difference denominator corrected).
///
/// State at screen point (x, y): W_u, W_v and q(x, y), w_n = w_{n−1} + A1 and q_n = q_{n−1} + D;
/// q(x+1, y) and q(x, y+1), each advanced by D; the x-difference numerators (constant on the
/// scanline) and the y-difference ones (advanced by O = −M and P = −N); and the reciprocals
/// 1/q(x, y), 1/q(x+1, y), 1/q(x, y+1). What neighbouring pixels share is cached: 1/q(x+1, y) is
/// the next pixel's 1/q(x, y), so each pixel needs two new reciprocals, 1/q(x+1, y) and 1/q(x, y+1),
/// and gets both from one division: 1/(q(x+1, y)·q(x, y+1)) times the other factor.
///
/// Operations per pixel (advance() + point() + differences()):
///   iterative (this): 6 additions, 11 multiplications, 1 division
///     advance(): W_u, W_v, q(x+1, y), q(x, y+1) and the two y-difference numerators, 6 additions;
///     the shared reciprocal, 1 multiplication and 1 division, and its split, 2 multiplications;
///     point(): 2 multiplications; differences(): 1/(q·q(x+1, y)), 1/(q·q(x, y+1)) and four
///     products, 6 multiplications.
///   direct (map_pixel_direct): 24 additions/subtractions, 24 multiplications, 3 divisions.
/// The point alone needs 3 additions, 2 multiplications and 1 division per pixel sequentially; this
/// walker always keeps the difference state too, so it costs 3 more additions and 3 more
/// multiplications even when differences() is not called.
///
/// @note The additions accumulate rounding: after n pixels each sum is off by about n ulps of its
/// largest term, far below float precision for a scanline of a few thousand pixels. Long walks can
/// restart from the closed form. q(x+1, y)·q(x, y+1) must neither overflow nor underflow (q of a
/// camera map is of the order of the view direction, about 1).
class ScanlineWalker {
public:
    /// @brief Starts at screen point (x0, y), e.g. (0.5, j + 0.5) for the centre of row j's first pixel.
    /// @param map the screen → top plane map; copied what is needed, need not outlive the walker.
    /// @note q(x, y), q(x+1, y) and q(x, y+1) must be non-zero at every point walked.
    ScanlineWalker(const RationalLinearMap& map, double x0, double y)
        : a1_(map.a1), a2_(map.a2), d_(map.d), wu_(map.a1 * x0 + map.b1 * y + map.c1), wv_(map.a2 * x0 + map.b2 * y + map.c2), q_(map.denominator(x0, y)), q_right_(q_ + map.d), q_below_(q_ + map.e) {
        const DifferenceNumerators k = map.difference_numerators();
        ux_num_ = k.ux_at(y), vx_num_ = k.vx_at(y);
        uy_num_ = k.uy_at(x0), vy_num_ = k.vy_at(x0);
        o_ = k.o(), p_ = k.p();
        inv_q_ = 1.0 / q_;
        split_reciprocal();
    }

    /// One pixel to the right: x ← x + 1.
    void advance() {
        wu_ += a1_, wv_ += a2_;
        q_ = q_right_, inv_q_ = inv_q_right_;  // the cached reciprocal: no division for 1/q(x, y)
        q_right_ += d_, q_below_ += d_;
        uy_num_ += o_, vy_num_ += p_;
        split_reciprocal();
    }

    /// The top-plane point of the current screen point.
    TopPlanePoint point() const { return {wu_ * inv_q_, wv_ * inv_q_}; }
    /// q at the current screen point (> 0: a camera ray that goes down).
    double denominator() const { return q_; }
    /// The forward differences at the current screen point, by the iterative formulas.
    ScreenDerivatives differences() const {
        const double inv_x = inv_q_ * inv_q_right_, inv_y = inv_q_ * inv_q_below_;
        return {ux_num_ * inv_x, vx_num_ * inv_x, uy_num_ * inv_y, vy_num_ * inv_y};
    }
    MappedPixel pixel() const { return {point(), differences()}; }

private:
    /// 1/q(x+1, y) and 1/q(x, y+1) from one division.
    void split_reciprocal() {
        const double inv_both = 1.0 / (q_right_ * q_below_);
        inv_q_right_ = q_below_ * inv_both;
        inv_q_below_ = q_right_ * inv_both;
    }

    double a1_, a2_, d_;            // per-pixel increments of W_u, W_v and of every q
    double wu_, wv_;                // numerators of u and v at (x, y)
    double q_, q_right_, q_below_;  // q(x, y), q(x+1, y), q(x, y+1)
    double inv_q_ = 0, inv_q_right_ = 0, inv_q_below_ = 0;
    double ux_num_ = 0, vx_num_ = 0;  // x-difference numerators: constant on the scanline
    double uy_num_ = 0, vy_num_ = 0;  // y-difference numerators at x
    double o_ = 0, p_ = 0;            // their per-pixel increments O, P
};

}  // namespace reliefdf
