#include "reliefdf/eval/scene.h"

#include <utility>

#include "reliefdf/bake/relaxed_cone_map.h"
#include "reliefdf/runtime/error.h"
#include "reliefdf/runtime/volume_schema.h"

namespace reliefdf::eval {
namespace {

/// The variants of `volume` that `tracer` can step, in output order. Throws when there are none.
std::vector<TracerVariant> tracer_variants(const Volume& volume, const ReliefTracer& tracer, const std::string& map) {
    std::vector<TracerVariant> methods;
    auto add = [&](TraceVariant v) { methods.push_back({std::string(to_string(v)), v}); };
    if (volume.find(kDonnellyGrid)) add(TraceVariant::Donnelly);
    if (volume.find(kRefinedGrid)) add(TraceVariant::Refined);
    if (tracer.binning()) add(TraceVariant::Cones);
    if (volume.find(kDonnellyUnsafeGrid)) add(TraceVariant::DonnellyUnsafe);
    if (volume.find(kRefinedUnsafeGrid)) add(TraceVariant::RefinedUnsafe);
    if (methods.empty()) throw Error("'" + map + "' has no donnelly, refined, donnelly_unsafe or refined_unsafe grid");
    return methods;
}

}  // namespace

Scene::Scene(Volume volume_, const MakeTracer& make_tracer, const std::string& map)
    : volume(std::move(volume_)),
      field(volume.shape.width, volume.shape.height, volume.surface_depth, volume.wrap),
      tracer(make_tracer(volume, field)),
      variants(tracer_variants(volume, tracer, map)),  // a file without grids fails before the bake
      cone_ratios(bake_relaxed_cone_map(field)),
      relaxed(field, cone_ratios) {}

}  // namespace reliefdf::eval
