#include "integrator.h"

#include "renderer.h"
#include "surface_shading.h"

#include "core/log.h"
#include "core/rng.h"
#include "core/sampling.h"

namespace dermis {

namespace {
constexpr int kMaxTransparentSteps = 64;

std::string str(const Vec3& v) {
    return fmt("(%.6g, %.6g, %.6g)", v.x, v.y, v.z);
}
} // namespace

PathTracer::PathTracer(const World& world, const RenderSettings& settings, const ModeTable& modes,
                       float pixelSpreadAngle, const Vec3& cameraForward)
    : world_(world), settings_(settings), modes_(modes), pixelSpread_(pixelSpreadAngle),
      cameraForward_(cameraForward) {}

ShadingMode PathTracer::modeFor(const MaterialDesc& m) const {
    return modes_.shadeAs[int(settings_.shading.modeFor(m))];
}

RGB PathTracer::emitted(const Ray& ray, bool hitSurface, float tHit, bool fromCamera, float bsdfPdf,
                        uint32_t receiverGroups) const {
    const LightSet& lights = world_.lights();
    RGB L(0);
    // Area lights in front of the surface, then the environment.
    for (size_t li = 0; li < lights.size(); ++li) {
        const Light& light = lights[li];
        if (fromCamera ? !light.visibleToCamera() : !light.illuminates(receiverGroups)) continue;
        float t, pdf;
        RGB Le;
        if (light.isEnvironment()) {
            if (hitSurface) continue;
            Le = light.evalEnvironment(ray.d, &pdf);
        } else if (!light.intersect(ray.o, ray.d, tHit, &t, &Le, &pdf)) {
            continue;
        }
        if (maxComponent(Le) <= 0) continue;
        L += Le *
             (fromCamera ? 1.0f : powerHeuristic(bsdfPdf, pdf * lights.selectionProbability(li)));
    }
    DERMIS_DCHECK(isFinite(L));
    return L;
}

RGB PathTracer::nextEvent(const Bsdf& bsdf, const SurfaceHit& at, uint64_t sourceTag, Rng& rng,
                          PathCounters& counters, DeferredShadow* defer) const {
    const LightSet& lights = world_.lights();
    if (lights.empty() || bsdf.isBlack()) return RGB(0);
    const float ul = rng.next();
    const Vec2 u(rng.next(), rng.next());
    LightSample ls;
    if (!lights.sample(at.p, ul, u, &ls)) return RGB(0);
    DERMIS_DCHECK(isFinite(ls.radiance) && std::isfinite(ls.pdf) && isFinite(ls.wi));
    // An unlinked light contributes nothing here, nor through emitted(): still unbiased.
    const Light& light = lights[size_t(ls.light)];
    if (!light.illuminates(world_.instance(at.instance).lightGroups)) return RGB(0);
    float bsdfPdf = 0;
    const RGB f = bsdf.eval(ls.wi, &bsdfPdf);
    if (maxComponent(f) <= 0) return RGB(0);
    Ray shadow;
    shadow.o = offsetRayOrigin(at.p, at.pError, at.ng, ls.wi);
    shadow.d = ls.wi;
    // Stop short of the light's own surface.
    shadow.tMax = std::isfinite(ls.distance) ? ls.distance * (1 - 1e-4f) : kInfinity;
    shadow.mask = light.shadowRayMask();
    ++counters.shadowRays;
    const float w = ls.delta ? 1.0f : powerHeuristic(ls.pdf, bsdfPdf);
    if (defer) {
        *defer = {shadow, f * ls.radiance * (w / ls.pdf), sourceTag, true};
        return RGB(0);
    }
    if (world_.occluded(shadow, sourceTag)) return RGB(0);
    return f * ls.radiance * (w / ls.pdf);
}

RGB PathTracer::cameraRadiance(const Ray& ray, Rng& rng, PathCounters& counters, FirstHit* first,
                               RGB* albedo, std::string* log) const {
    PathState st;
    st.coneSpread = pixelSpread_;
    DeferredShadow shadow;
    st.deferShadow = &shadow;
    RGB L = trace(ray, st, RGB(1), rng, counters, first, albedo, log);
    if (shadow.pending && !world_.occluded(shadow.ray, shadow.sourceTag)) L += shadow.contribution;
    return L;
}

RGB PathTracer::cameraRadiance(const Ray& ray, const TracedHit& firstHit, Rng& rng,
                               PathCounters& counters, FirstHit* first, RGB* albedo,
                               DeferredShadow* firstShadow) const {
    PathState st;
    st.coneSpread = pixelSpread_;
    st.given = &firstHit;
    st.deferShadow = firstShadow;
    return trace(ray, st, RGB(1), rng, counters, first, albedo, nullptr);
}

RGB PathTracer::trace(Ray ray, PathState st, RGB beta, Rng& rng, PathCounters& counters,
                      FirstHit* first, RGB* albedo, std::string* log) const {
    RGB L(0);
    const Vec3 cameraDir = ray.d;
    for (;;) {
        SurfaceHit hit;
        bool found;
        if (st.given) {
            found = st.given->found;
            if (found) hit = *st.given->hit;
            st.given = nullptr;
        } else {
            found = world_.intersect(ray, &hit, st.sourceTag);
        }
        const RGB le = emitted(ray, found, found ? hit.t : kInfinity, st.fromCamera, st.prevBsdfPdf,
                               st.receiverGroups);
        DERMIS_DCHECK(isFinite(le));
        L += beta * le;
        if (log && maxComponent(le) > 0)
            *log += fmt("  emitted %s, throughput %s\n", str(le).c_str(), str(beta).c_str());
        if (!found) {
            if (log) *log += fmt("depth %d: escaped along %s\n", st.depth, str(ray.d).c_str());
            break;
        }
        st.coneWidth += st.coneSpread * hit.t;

        const MaterialDesc& mat = world_.material(hit.material);
        const InstanceDesc& inst = world_.instance(hit.instance);
        st.sourceTag = inst.primId;
        // The camera looks through instances it may not see, and through single-sided
        // surfaces (glTF's and UsdGeom's doubleSided false) seen from behind; other rays see
        // both (shadows, reflections).
        const bool unseen = !inst.visibleToCamera ||
                            (!(mat.doubleSided && inst.doubleSided) && glm::dot(hit.ng, ray.d) > 0);
        if (st.fromCamera && unseen && st.culledSteps < kMaxTransparentSteps) {
            ++st.culledSteps;
            ray.o = offsetRayOrigin(hit.p, hit.pError, hit.ng, ray.d);
            ray.tMin = 0;
            ray.tMax = kInfinity;
            continue;
        }
        const ShadingMode mode = modeFor(mat);
        const ShadingContext ctx = makeShadingContext(world_, hit, -ray.d, st.coneWidth);
        ShadedSurface surf;
        shadeHit(world_, hit, ctx, mode, settings_.shading.normalMapChoice, &surf);
        if (log)
            *log += fmt("depth %d: hit prim %u face %u at %s, t %.6g, material '%s' (%s), "
                        "throughput %s\n",
                        st.depth, inst.primId, hit.face, str(hit.p).c_str(), hit.t,
                        mat.name.c_str(), shadingModeName(mode), str(beta).c_str());

        if (first && st.depth == 0 && st.transparentSteps == 0) {
            PixelFirstHit& aovs = first->aovs;
            aovs.depth = hit.t * std::abs(glm::dot(cameraDir, cameraForward_));
            aovs.normal = ctx.ns;
            aovs.uv = hit.hasUv ? hit.uv : Vec2(0);
            aovs.primId = int32_t(inst.primId);
            aovs.instanceId = int32_t(inst.instanceId);
            aovs.elementId = int32_t(inst.mesh >= 0 ? hit.face : 0);
            first->location = {int32_t(hit.instance), hit.triangle, hit.b1, hit.b2};
        }
        // Cut-outs and partial opacity: continue straight through with probability 1 - opacity.
        if (surf.opacity < 1 && st.transparentSteps < kMaxTransparentSteps &&
            rng.next() >= surf.opacity) {
            ++st.transparentSteps;
            ray.o = offsetRayOrigin(hit.p, hit.pError, hit.ng, ray.d);
            ray.tMin = 0;
            ray.tMax = kInfinity;
            continue;
        }
        if (albedo && st.depth == 0) *albedo = surf.bsdf.albedoEstimate();
        DERMIS_DCHECK(isFinite(surf.emission));
        L += beta * surf.emission;
        if (st.depth >= settings_.maxDepth) break;

        // The albedo AOV above is the whole surface's; the method may keep part of it.
        const SubsurfaceMethod* method = modes_.method[int(mode)];
        if (method) {
            const RGB ownLight = method->adjustSurface(hit, ctx, surf);
            DERMIS_DCHECK(isFinite(ownLight));
            L += beta * ownLight;
            if (log)
                *log += fmt("  subsurface light the method adds at the surface %s\n",
                            str(ownLight).c_str());
        }
        const Bsdf* bsdf = &surf.bsdf;
        const RGB direct = nextEvent(*bsdf, hit, st.sourceTag, rng, counters, st.deferShadow);
        DERMIS_DCHECK(isFinite(direct));
        L += beta * direct;
        if (st.deferShadow) { // the first light sample only: later ones are not coherent
            st.deferShadow->contribution *= beta;
            DERMIS_DCHECK(isFinite(st.deferShadow->contribution));
            st.deferShadow = nullptr;
        }

        SubsurfaceEvent sub;
        if (method) {
            sub = method->scatter({hit, ctx, surf, st.coneWidth}, rng, counters);
            L += beta * sub.emitted;
            beta *= sub.weight;
            if (log)
                *log += fmt("  subsurface: %s, weight %s, emitted %s\n",
                            sub.kind == SubsurfaceEvent::Kind::Surface  ? "surface"
                            : sub.kind == SubsurfaceEvent::Kind::Exited ? "exited"
                                                                        : "absorbed",
                            str(sub.weight).c_str(), str(sub.emitted).c_str());
            if (sub.kind == SubsurfaceEvent::Kind::Absorbed) break;
            if (sub.kind == SubsurfaceEvent::Kind::Exited) {
                hit = sub.exit;
                bsdf = &sub.exitBsdf;
                if (log) *log += fmt("  left the medium at %s\n", str(hit.p).c_str());
                L += beta * nextEvent(*bsdf, hit, st.sourceTag, rng, counters);
            }
        }
        // Continue the path.
        st.receiverGroups = world_.instance(hit.instance).lightGroups;
        BsdfSample bs;
        const Vec3 u(rng.next(), rng.next(), rng.next());
        if (!bsdf->sample(u, &bs)) break;
        beta *= bs.weight;
        st.prevBsdfPdf = bs.pdf;
        st.fromCamera = false;
        st.coneSpread += bs.specular ? 0.02f : 0.2f;
        ++st.depth;
        if (st.depth > 3) {
            const float q = std::min(0.95f, maxComponent(beta));
            if (rng.next() >= q) break;
            beta /= q;
        }
        DERMIS_DCHECK(isFinite(beta));
        if (!isFinite(beta) || maxComponent(beta) <= 0) break;
        ray.o = offsetRayOrigin(hit.p, hit.pError, hit.ng, bs.wi);
        ray.d = bs.wi;
        ray.tMin = 0;
        ray.tMax = kInfinity;
        ++counters.bounceRays;
    }
    DERMIS_DCHECK(isFinite(L));
    return L;
}

RGB PathTracer::layerIrradiance(const SurfaceHit& at, Rng& rng, int lightRays, int cosineRays,
                                bool indirect, PathCounters& counters, RGB* albedo) const {
    const LightSet& lights = world_.lights();
    lightRays = lights.empty() ? 0 : std::max(lightRays, 0);
    cosineRays = std::max(cosineRays, 0);
    if (lightRays + cosineRays == 0) return RGB(0);
    // The outside is where the authored normals point; the layer there is the material's own
    // specular layer, seen along that normal, shaded in the material's own mode (not a
    // pass's substitute): its specular normal map.
    const Vec3 n = at.ns;
    const ShadingContext ctx = makeShadingContext(world_, at, n, 0);
    ShadedSurface surf;
    shadeHit(world_, at, ctx, settings_.shading.modeFor(world_.material(at.material)),
             settings_.shading.normalMapChoice, &surf);
    if (albedo) *albedo = surf.baseColor;
    const Bsdf& layer = surf.bsdf;
    const uint64_t tag = world_.instance(at.instance).primId;
    const uint32_t groups = world_.instance(at.instance).lightGroups;
    const float nl = float(lightRays), nc = float(cosineRays);
    RGB fromLights(0), fromCosine(0);
    for (int k = 0; k < lightRays; ++k) {
        // A light sample, weighted against the cosine sampling below.
        const float ul = rng.next();
        const Vec2 u(rng.next(), rng.next());
        LightSample ls;
        if (!lights.sample(at.p, ul, u, &ls)) continue;
        const Light& light = lights[size_t(ls.light)];
        if (!light.illuminates(groups)) continue;
        const float cosT = glm::dot(n, ls.wi);
        const RGB passes = layer.layerTransmittanceIn(ls.wi);
        if (!(cosT > 0 && ls.pdf > 0 && maxComponent(passes) > 0)) continue;
        Ray shadow;
        shadow.o = offsetRayOrigin(at.p, at.pError, ctx.ng, ls.wi);
        shadow.d = ls.wi;
        shadow.tMax = std::isfinite(ls.distance) ? ls.distance * (1 - 1e-4f) : kInfinity;
        shadow.mask = light.shadowRayMask();
        ++counters.shadowRays;
        if (world_.occluded(shadow, tag)) continue;
        const float w = ls.delta ? 1.0f : powerHeuristic(nl * ls.pdf, nc * cosT / kPi);
        fromLights += passes * ls.radiance * (cosT * w / ls.pdf);
    }
    for (int k = 0; k < cosineRays; ++k) {
        // A cosine-sampled direction: L cos T / pdf = pi L T, the path's radiance MIS-weighted
        // against the light sampling above where it reaches an emitter.
        Ray r;
        r.d = Frame(n).toWorld(sampleCosineHemisphere(Vec2(rng.next(), rng.next())));
        const float pdf = std::max(glm::dot(n, r.d), 0.0f) / kPi;
        const RGB passes = layer.layerTransmittanceIn(r.d); // 0 below the geometric surface
        if (!(pdf > 0) || !(maxComponent(passes) > 0)) continue;
        r.o = offsetRayOrigin(at.p, at.pError, ctx.ng, r.d);
        ++counters.bounceRays;
        // The emitters this ray reaches are weighted against `lightRays` light samples: the
        // pdf the tracer's MIS sees is this technique's share.
        const float misPdf = lightRays ? pdf * nc / nl : kInfinity;
        RGB Li;
        if (indirect) {
            PathState st;
            st.fromCamera = false;
            st.prevBsdfPdf = misPdf;
            st.depth = 1;
            st.sourceTag = tag;
            st.receiverGroups = groups;
            Li = trace(r, st, RGB(1), rng, counters, nullptr, nullptr, nullptr);
        } else {
            SurfaceHit h;
            const bool found = world_.intersect(r, &h, tag);
            Li = emitted(r, found, found ? h.t : kInfinity, false, misPdf, groups);
        }
        fromCosine += kPi * passes * Li;
    }
    return (lightRays ? fromLights / nl : RGB(0)) + (cosineRays ? fromCosine / nc : RGB(0));
}

} // namespace dermis
