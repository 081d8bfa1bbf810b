#include "tracer_binding.h"

#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "arguments.h"
#include "errors.h"
#include "numpy_arrays.h"
#include "reliefdf/runtime/height_field.h"
#include "reliefdf/runtime/relief_tracer.h"
#include "reliefdf/runtime/volume.h"

namespace reliefdf::python {

namespace nb = nanobind;

namespace {

/// Rays per task: large enough that trace_batch interleaves full lanes and a task outweighs its
/// scheduling, small enough that both cores of a 2-core machine get many (bench_tracer's grain).
constexpr std::size_t kRaysPerTask = 4096;
/// Between rounds of rays the call takes the GIL back and checks for signals (Ctrl-C): a round is
/// sized to take about this long, from the rays per second of the rounds before.
constexpr double kRoundSeconds = 0.05;
/// The first round's rays per thread: a trace_batch chunk. Rays at the travel bound cost up to
/// √2 · max_travel · R walk cells each, so the first round is small, and the next ones grow at most 8×.
constexpr std::size_t kFirstRoundRaysPerThread = 256;

/// The tracer over a Python Volume: it keeps the Volume object alive (the tracer refers into it;
/// Python cannot change a Volume) and the height field rebuilt from its surface samples.
struct Tracer {
    Tracer(nb::handle volume_object, const Volume& volume)
        : owner(nb::borrow(volume_object)), field(checked_field(volume)), tracer(traceable(volume, field)) {}

    static HeightField checked_field(const Volume& volume) {
        if (volume.surface_depth.empty())
            throw nb::value_error("the volume has no surface samples (a format 1 file); bake it again to trace it");
        return HeightField(volume.shape.width, volume.shape.height, volume.surface_depth, volume.wrap);
    }
    static ReliefTracer traceable(const Volume& volume, const HeightField& field) {
        try {
            return ReliefTracer(volume, field);
        } catch (const std::invalid_argument& e) {
            throw nb::value_error((std::string("the volume cannot be traced: ") + e.what()).c_str());
        }
    }

    nb::object owner;
    const HeightField field;
    const ReliefTracer tracer;
};

TraceOptions trace_options(const std::string& variant, const std::string& mode, const RealArgument& epsilon,
                           const RealArgument& handoff, const std::string& walk, const IntArgument& max_steps,
                           const IntArgument& fixed_steps, const RealArgument& max_travel) {
    TraceOptions o;
    const std::optional<TraceVariant> v = parse_trace_variant(variant);
    if (!v) throw nb::value_error(("variant: '" + variant + "' is not donnelly, refined or cones").c_str());
    o.variant = *v;
    if (mode != "converge" && mode != "fixed") throw nb::value_error(("mode: '" + mode + "' is not converge or fixed").c_str());
    o.mode = mode == "converge" ? TraceMode::Converge : TraceMode::FixedSteps;
    o.epsilon = real_argument(epsilon, "epsilon", kEpsilonRange);
    o.handoff_cells = real_argument(handoff, "handoff", kHandoffRange);
    const std::optional<ExactWalk> w = parse_exact_walk(walk);
    if (!w) throw nb::value_error(("walk: '" + walk + "' is not cells or pyramid").c_str());
    o.walk = *w;
    o.max_steps = integer_argument(max_steps, "max_steps", kMaxStepsRange);
    o.fixed_steps = integer_argument(fixed_steps, "fixed_steps", kFixedStepsRange);
    o.max_travel_depths = real_argument(max_travel, "max_travel", kMaxTravelDepthsRange);
    return o;
}

/// The threads keyword of trace() and visible(): 0 = all cores.
int thread_count(const IntArgument& threads) { return integer_argument(threads, "threads", kThreadsRange); }

/// `body(begin, end)` over [0, n) in tasks of at most kRaysPerTask, on at most `threads` threads (0:
/// all cores), without the GIL. The rays go in rounds of about kRoundSeconds; between rounds the GIL
/// is taken back and pending signals are handled (PyErr_CheckSignals): a KeyboardInterrupt (Ctrl-C)
/// or another exception a signal handler raises ends the call, raising it. The results do not
/// depend on the rounds: every ray is traced on its own.
template <class Body>
void parallel_chunks(std::size_t n, int threads, const Body& body) {
    tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
    const std::size_t concurrency = std::size_t(std::max(1, arena.max_concurrency()));
    std::size_t round = kFirstRoundRaysPerThread * concurrency;
    for (std::size_t first = 0; first < n;) {
        const std::size_t last = first + std::min(round, n - first);
        // Tasks small enough that every thread gets a few of the round.
        const std::size_t grain = std::clamp<std::size_t>((last - first) / (4 * concurrency), 1, kRaysPerTask);
        const auto start = std::chrono::steady_clock::now();
        {
            nb::gil_scoped_release release;
            arena.execute([&] {
                tbb::parallel_for(tbb::blocked_range<std::size_t>(first, last, grain),
                                  [&](const tbb::blocked_range<std::size_t>& r) { body(r.begin(), r.end()); });
            });
        }
        if (PyErr_CheckSignals() != 0) throw nb::python_error();
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const double rays = double(last - first);
        const double next = seconds > 0 ? rays * kRoundSeconds / seconds : rays * 8;
        round = std::size_t(std::clamp(next, double(concurrency), rays * 8));
        first = last;
    }
}

nb::dict trace(const Tracer& self, nb::handle entries_object, nb::handle directions_object, const TraceOptions& options,
               const IntArgument& threads_argument) {
    const int threads = thread_count(threads_argument);
    const auto entries = rows_of(entries_object, 2, "entries");
    const auto directions = rows_of(directions_object, 3, "directions");
    const std::size_t n = entries.shape(0);
    if (directions.shape(0) != n)
        throw nb::value_error(("entries has " + std::to_string(n) + " rows, directions " + std::to_string(directions.shape(0))).c_str());
    OwnedArray<bool> hit(n), converged(n), bound(n);
    OwnedArray<double> t(n), x(n), y(n), z(n);
    OwnedArray<std::int32_t> steps(n), fetches(n);
    const double* e = entries.data();
    const double* d = directions.data();
    parallel_chunks(n, threads, [&](std::size_t begin, std::size_t end) {
        // trace_batch takes (x, y) pairs, Directions and TraceHits: the task's rays in those types.
        const std::size_t count = end - begin;
        std::vector<std::pair<double, double>> xy(count);
        std::vector<Direction> dirs(count);
        std::vector<TraceHit> hits(count);
        for (std::size_t i = 0; i < count; ++i) {
            const std::size_t r = begin + i;
            xy[i] = {e[2 * r], e[2 * r + 1]};
            dirs[i] = {d[3 * r], d[3 * r + 1], d[3 * r + 2]};
        }
        self.tracer.trace_batch(xy, dirs, options, hits);
        for (std::size_t i = 0; i < count; ++i) {
            const std::size_t r = begin + i;
            const TraceHit& h = hits[i];
            hit.data[r] = h.hit;
            converged.data[r] = h.converged;
            bound.data[r] = h.bound;
            t.data[r] = h.t;
            x.data[r] = h.x;
            y.data[r] = h.y;
            z.data[r] = h.z;
            steps.data[r] = h.steps;
            fetches.data[r] = h.fetches;
        }
    });
    nb::dict out;
    out["hit"] = hit.array;
    out["t"] = t.array;
    out["x"] = x.array;
    out["y"] = y.array;
    out["z"] = z.array;
    out["steps"] = steps.array;
    out["fetches"] = fetches.array;
    out["converged"] = converged.array;
    out["bound"] = bound.array;
    return out;
}

nb::ndarray<nb::numpy, bool, nb::ndim<1>> visible(const Tracer& self, nb::handle points_object, nb::handle directions_object,
                                                  const std::string& walk_name, const RealArgument& max_travel_argument,
                                                  const IntArgument& threads_argument) {
    const int threads = thread_count(threads_argument);
    const double max_travel = real_argument(max_travel_argument, "max_travel", kMaxTravelDepthsRange);
    const auto points = rows_of(points_object, 3, "points");
    const auto directions = rows_of(directions_object, 3, "directions");
    const std::size_t n = points.shape(0);
    if (directions.shape(0) != n)
        throw nb::value_error(("points has " + std::to_string(n) + " rows, directions " + std::to_string(directions.shape(0))).c_str());
    const std::optional<ExactWalk> walk = parse_exact_walk(walk_name);
    if (!walk) throw nb::value_error(("walk: '" + walk_name + "' is not cells or pyramid").c_str());
    OwnedArray<bool> out(n);
    const double* p = points.data();
    const double* d = directions.data();
    // visible() takes its input as given; what trace() refuses ray by ray is refused here up front.
    constexpr double kMaxTexel = 1099511627776.0;  // 2^40, trace()'s limit on entries
    for (std::size_t i = 0; i < 3 * n; ++i)
        if (!(std::abs(p[i]) <= kMaxTexel) || !(std::abs(d[i]) <= 1.0))
            throw nb::value_error(("row " + std::to_string(i / 3) + ": points must be finite and within 2^40 texels, "
                                                                    "direction components finite and within [-1, 1]")
                                      .c_str());
    parallel_chunks(n, threads, [&](std::size_t begin, std::size_t end) {
        for (std::size_t r = begin; r < end; ++r)
            out.data[r] =
                self.tracer.visible(p[3 * r], p[3 * r + 1], p[3 * r + 2], {d[3 * r], d[3 * r + 1], d[3 * r + 2]}, *walk, max_travel);
    });
    return out.array;
}

}  // namespace

void bind_tracer(nb::module_& m) {
    const TraceOptions d;
    nb::class_<Tracer>(m, "Tracer",
                       "Sphere-traces view rays through a Volume's grids and finishes them exactly on its surface samples "
                       "(the library's ReliefTracer). Keeps the volume alive; safe to use from several threads.")
        .def(
            "__init__",
            [](Tracer* self, nb::handle volume) {
                if (!nb::isinstance<Volume>(volume))
                    raise_wrong_type("volume", "a reliefdf.Volume (from reliefdf.bake or reliefdf.read)", volume);
                new (self) Tracer(volume, nb::cast<const Volume&>(volume));
            },
            nb::arg("volume").none(), nb::sig("def __init__(self, volume: Volume) -> None"),
            "A tracer over `volume`. Raises TypeError for anything but a Volume, ValueError for a volume without "
            "surface samples or one it cannot step.")
        .def(
            "trace",
            [](const Tracer& self, nb::handle entries, nb::handle directions, const std::string& variant, const std::string& mode,
               RealArgument epsilon, RealArgument handoff, const std::string& walk, IntArgument max_steps,
               IntArgument fixed_steps, RealArgument max_travel, IntArgument threads) {
                const TraceOptions options =
                    trace_options(variant, mode, epsilon, handoff, walk, max_steps, fixed_steps, max_travel);
                return with_memory_error("trace", [&] { return trace(self, entries, directions, options, threads); });
            },
            nb::arg("entries"), nb::arg("directions"), nb::kw_only(), nb::arg("variant") = std::string(to_string(d.variant)),
            nb::arg("mode") = "converge", nb::arg("epsilon") = d.epsilon, nb::arg("handoff") = d.handoff_cells,
            nb::arg("walk") = std::string(to_string(d.walk)), nb::arg("max_steps") = d.max_steps,
            nb::arg("fixed_steps") = d.fixed_steps, nb::arg("max_travel") = d.max_travel_depths, nb::arg("threads") = 0,
            "Traces N rays: entries (N, 2) are texel (x, y) on the top plane, directions (N, 3) unit vectors going "
            "down (z > 0).\n\n"
            "variant: the grid that steps ('donnelly', 'refined' or 'cones'; missing grids fall back to donnelly).\n"
            "mode: 'converge' (step to epsilon, then the exact first hit) or 'fixed' (exactly fixed_steps steps).\n"
            "handoff, walk, max_steps: as TraceOptions in the C++ API. threads: 0 = all cores.\n"
            "max_travel: converge mode: the exact walk gives up once a ray has travelled max_travel relief depths "
            "horizontally without a hit (TraceOptions::max_travel_depths), in [1e-3, 1e9].\n"
            "Returns a dict of arrays of length N: hit, converged, bound (bool); t, x, y, z (float64, texels); steps, "
            "fetches (int32). Rays that are not finite or do not go down give hit = False; rays that gave up at "
            "max_travel give hit = False and bound = True.\n"
            "Releases the GIL; checks for signals between rounds of rays, so Ctrl-C raises KeyboardInterrupt. "
            "Raises ValueError for bad shapes or options.")
        .def(
            "visible",
            [](const Tracer& self, nb::handle points, nb::handle directions, const std::string& walk, RealArgument max_travel,
               IntArgument threads) {
                return with_memory_error("visible", [&] { return visible(self, points, directions, walk, max_travel, threads); });
            },
            nb::arg("points"), nb::arg("directions"), nb::kw_only(), nb::arg("walk") = "pyramid",
            nb::arg("max_travel") = kDefaultMaxTravelDepths, nb::arg("threads") = 0,
            "Whether each surface point (N, 3: texel x, y and depth z) sees the top plane along its direction "
            "(N, 3: unit vectors going up, z < 0) past the relief. Returns a bool array of length N; False where "
            "the walk up gives up after max_travel relief depths of horizontal travel.\n"
            "Releases the GIL and uses all cores (threads = 0); checks for signals between rounds, as trace.");
}

}  // namespace reliefdf::python
