#include "renderer.h"

#include "core/log.h"
#include "core/rng.h"
#include "core/sampling.h"
#include "subsurface.h"

#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace dermis {

std::string validateSettings(RenderSettings& s) {
    std::string msg;
    auto note = [&](const std::string& m) { msg += (msg.empty() ? "" : "; ") + m; };
    if (s.width <= 0 || s.height <= 0 || s.width > 65536 || s.height > 65536 ||
        int64_t(s.width) * s.height > (int64_t(1) << 28)) {
        note("image size " + std::to_string(s.width) + "x" + std::to_string(s.height) +
             " is not usable (1 to 65536 per side)");
        s.width = std::clamp(s.width, 1, 65536);
        s.height = std::clamp(s.height, 1, 65536);
    }
    if (s.samplesPerPixel <= 0 || s.samplesPerPixel > (1 << 24)) {
        note("samples per pixel " + std::to_string(s.samplesPerPixel) +
             " out of range (1 to 16777216)");
        s.samplesPerPixel = std::clamp(s.samplesPerPixel, 1, 1 << 24);
    }
    if (s.maxDepth < 0 || s.maxDepth > 1024) {
        note("maximum depth " + std::to_string(s.maxDepth) + " out of range (0 to 1024)");
        s.maxDepth = std::clamp(s.maxDepth, 0, 1024);
    }
    if (s.threads < 0 || s.threads > 4096) {
        note("thread count " + std::to_string(s.threads) + " out of range (0 = all cores)");
        s.threads = 0;
    }
    return msg;
}

Renderer::Renderer(const World& world, const Camera& camera, const RenderSettings& settings)
    : world_(world), camera_(camera), settings_(settings) {
    film_.resize(settings_.width, settings_.height);
    if (settings_.shading.mode == ShadingMode::SssRandomWalk)
        for (const std::string& name : world_.openSkinMeshes())
            logOnce(LogLevel::Warning, "open:" + name,
                    "mesh '" + name +
                        "' is not closed: the random walk can leave it through its "
                        "open boundary, so its subsurface light is too dark near the opening");
    if (settings_.shading.mode == ShadingMode::SssDipole) {
        const int rays = std::clamp(settings_.dipole.irradianceRays, 1, 4096);
        dipole_ = std::make_unique<DipoleCache>(
            world_, settings_.dipole,
            [this, rays](const SurfaceHit& at, const Vec3& n, Rng& rng) {
                return directIrradiance(at, n, rng, rays);
            },
            settings_.seed);
    }
}

Renderer::~Renderer() = default;

int Renderer::passSize() const {
    // Small passes first for a fast first image, then larger ones for throughput.
    const int done = film_.samplesPerPixel();
    return std::clamp(done, 1, 16);
}

namespace {
constexpr int kMaxTransparentSteps = 64;
// What the skin's specular layer reflects (the subsurface modes' Bsdf is that layer alone);
// the rest enters the medium.
float specularLayerAlbedo(const Bsdf& specularOnly) {
    return std::clamp(luminance(specularOnly.albedoEstimate()), 0.0f, 1.0f);
}
} // namespace

ShadingContext Renderer::shadingContext(const SurfaceHit& hit, const Vec3& wo,
                                        float coneWidth) const {
    ShadingContext ctx;
    ctx.p = hit.p;
    ctx.wo = wo;
    const bool frontFacing = glm::dot(hit.ng, ctx.wo) >= 0;
    ctx.ng = frontFacing ? hit.ng : -hit.ng;
    // The interpolated normal follows the geometric side (two-sided shading).
    ctx.ns = glm::dot(hit.ns, ctx.ng) >= 0 ? hit.ns : -hit.ns;
    const Vec3 t = safeNormalize(Vec3(hit.tangent) - ctx.ns * glm::dot(ctx.ns, Vec3(hit.tangent)),
                                 Frame(ctx.ns).t);
    ctx.tangent = t;
    ctx.bitangent = glm::cross(ctx.ns, t) * (hit.tangent.w < 0 ? -1.0f : 1.0f);
    ctx.normalToWorld = world_.normalMatrix(hit.instance);
    ctx.uv = hit.uv;
    ctx.uvFootprint = coneWidth * hit.uvPerWorld;
    return ctx;
}

RGB Renderer::emitted(const Ray& ray, bool hitSurface, float tHit, bool fromCamera,
                      float bsdfPdf) const {
    const LightSet& lights = world_.lights();
    RGB L(0);
    // Area lights in front of the surface, then the environment.
    for (size_t li = 0; li < lights.size(); ++li) {
        const Light& light = lights[li];
        if (fromCamera && !light.visibleToCamera()) continue;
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
    return L;
}

RGB Renderer::directIrradiance(const SurfaceHit& at, const Vec3& n, Rng& rng, int rays) const {
    const LightSet& lights = world_.lights();
    if (lights.empty() || rays <= 0) return RGB(0);
    const uint64_t tag = world_.instance(at.instance).primId;
    RGB E(0);
    for (int k = 0; k < rays; ++k) {
        // A light sample, weighted against the cosine sampling below.
        const float ul = rng.next();
        const Vec2 u(rng.next(), rng.next());
        LightSample ls;
        if (lights.sample(at.p, ul, u, &ls)) {
            const float cosT = glm::dot(n, ls.wi);
            if (cosT > 0 && ls.pdf > 0) {
                Ray shadow;
                shadow.o = offsetRayOrigin(at.p, at.pError, n, ls.wi);
                shadow.d = ls.wi;
                shadow.tMax = std::isfinite(ls.distance) ? ls.distance * (1 - 1e-4f) : kInfinity;
                counters_.shadowRays.fetch_add(1, std::memory_order_relaxed);
                if (!world_.occluded(shadow, tag)) {
                    const float w = ls.delta ? 1.0f : powerHeuristic(ls.pdf, cosT / kPi);
                    E += ls.radiance * (cosT * w / ls.pdf);
                }
            }
        }
        // A cosine-sampled ray: L cos / pdf = pi L, weighted against the light sampling.
        Ray r;
        r.d = Frame(n).toWorld(sampleCosineHemisphere(Vec2(rng.next(), rng.next())));
        r.o = offsetRayOrigin(at.p, at.pError, n, r.d);
        const float pdf = std::max(glm::dot(n, r.d), 0.0f) / kPi;
        if (!(pdf > 0)) continue;
        SurfaceHit h;
        const bool found = world_.intersect(r, &h, tag);
        counters_.bounceRays.fetch_add(1, std::memory_order_relaxed);
        E += kPi * emitted(r, found, found ? h.t : kInfinity, false, pdf);
    }
    return E / float(rays);
}

RGB Renderer::radiance(const Ray& cameraRay, Rng& rng, PixelFirstHit* first, RGB* albedo) const {
    RGB L(0), beta(1);
    Ray ray = cameraRay;
    const LightSet& lights = world_.lights();
    float prevBsdfPdf = 0;  // solid-angle pdf of the direction that made `ray`
    bool fromCamera = true; // the ray is a camera ray (or continues one through cut-outs)
    float coneWidth = 0, coneSpread = camera_.pixelSpreadAngle();
    int transparentSteps = 0;
    uint64_t sourceTag = ~0ull;
    for (int depth = 0;;) {
        SurfaceHit hit;
        const bool found = world_.intersect(ray, &hit, sourceTag);
        L += beta * emitted(ray, found, found ? hit.t : kInfinity, fromCamera, prevBsdfPdf);
        if (!found) break;
        coneWidth += coneSpread * hit.t;

        const MaterialDesc& mat = world_.material(hit.material);
        const ShadingContext ctx = shadingContext(hit, -ray.d, coneWidth);
        ShadedSurface surf;
        shadeSurface(mat, world_.textures(), world_.textureHandles(), ctx, settings_.shading, &surf,
                     world_.materialRuntime(hit.material));
        if (hit.hasColor && mat.diffuseColor.texture < 0) {
            // displayColor tints materials that have no colour texture (UsdPreviewSurface
            // fallback).
            surf.baseColor *= hit.color;
        }
        const InstanceDesc& inst = world_.instance(hit.instance);
        sourceTag = inst.primId;

        if (first && depth == 0 && transparentSteps == 0) {
            first->depth = hit.t * std::abs(glm::dot(cameraRay.d, camera_.forward()));
            first->normal = ctx.ns;
            first->primId = int32_t(inst.primId);
            first->instanceId = int32_t(inst.instanceId);
            first->elementId = int32_t(world_.instance(hit.instance).mesh >= 0 ? hit.face : 0);
        }
        // Cut-outs and partial opacity: continue straight through with probability 1 - opacity.
        if (surf.opacity < 1 && transparentSteps < kMaxTransparentSteps) {
            if (rng.next() >= surf.opacity) {
                ++transparentSteps;
                ray.o = offsetRayOrigin(hit.p, hit.pError, hit.ng, ray.d);
                ray.tMin = 0;
                ray.tMax = kInfinity;
                continue;
            }
        }
        if (albedo && depth == 0) *albedo = surf.bsdf.albedoEstimate();
        L += beta * surf.emission;
        if (depth >= settings_.maxDepth) break;

        // Next-event estimation from a point with a Bsdf (the surface, or a subsurface exit).
        auto nextEvent = [&](const Bsdf& b, const SurfaceHit& at) {
            if (lights.empty() || b.isBlack()) return;
            const float ul = rng.next();
            const Vec2 u(rng.next(), rng.next());
            LightSample ls;
            if (!lights.sample(at.p, ul, u, &ls)) return;
            float bsdfPdf = 0;
            const RGB f = b.eval(ls.wi, &bsdfPdf);
            if (maxComponent(f) <= 0) return;
            Ray shadow;
            shadow.o = offsetRayOrigin(at.p, at.pError, at.ng, ls.wi);
            shadow.d = ls.wi;
            shadow.tMin = 0;
            // Stop short of the light's own surface.
            shadow.tMax = std::isfinite(ls.distance) ? ls.distance * (1 - 1e-4f) : kInfinity;
            counters_.shadowRays.fetch_add(1, std::memory_order_relaxed);
            if (!world_.occluded(shadow, sourceTag)) {
                const float w = ls.delta ? 1.0f : powerHeuristic(ls.pdf, bsdfPdf);
                L += beta * f * ls.radiance * (w / ls.pdf);
            }
        };
        const Bsdf* bsdf = &surf.bsdf;
        nextEvent(*bsdf, hit);

        if (dipole_ && mat.type == MaterialType::Skin) {
            // The specular layer is the Bsdf; what passes it comes back out as the dipole's
            // exitance through a Lambertian exit (the random walk's conventions).
            const float eSpec = specularLayerAlbedo(*bsdf);
            L += beta * (1 - eSpec) *
                 dipole_->radiantExitance(hit.instance, hit.p, mat, surf.baseColor) / kPi;
        }
        Bsdf exitBsdf;
        if (settings_.shading.mode == ShadingMode::SssRandomWalk &&
            mat.type == MaterialType::Skin) {
            // The specular layer reflects E_spec; the rest enters the medium (diffuse
            // transmission), walks, and leaves through a Lambertian exit.
            const float eSpec = specularLayerAlbedo(*bsdf);
            const float pSpec = eSpec > 0 ? std::clamp(eSpec, 0.05f, 0.95f) : 0.0f;
            if (rng.next() >= pSpec) {
                beta *= (1 - eSpec) / (1 - pSpec);
                const Vec3 dirIn =
                    Frame(-ctx.ng).toWorld(sampleCosineHemisphere(Vec2(rng.next(), rng.next())));
                WalkResult walk;
                if (!randomWalk(world_, hit, dirIn,
                                mediumFromMaterial(mat.scattering, surf.baseColor), rng, &walk))
                    break;
                counters_.mediumRays.fetch_add(uint64_t(walk.steps), std::memory_order_relaxed);
                beta *= walk.weight;
                hit = walk.exit;
                exitBsdf.setGeometry(walk.exitNormal, walk.exitNormal);
                const Vec3 n[3] = {walk.exitNormal, walk.exitNormal, walk.exitNormal};
                exitBsdf.setDiffuse(RGB(1), n, false);
                exitBsdf.finalize();
                bsdf = &exitBsdf;
                nextEvent(*bsdf, hit);
            } else {
                beta /= pSpec;
            }
        }
        // Continue the path.
        BsdfSample bs;
        const Vec3 u(rng.next(), rng.next(), rng.next());
        if (!bsdf->sample(u, &bs)) break;
        beta *= bs.weight;
        prevBsdfPdf = bs.pdf;
        fromCamera = false;
        coneSpread += bs.specular ? 0.02f : 0.2f;
        ++depth;
        if (depth > 3) {
            const float q = std::min(0.95f, maxComponent(beta));
            if (rng.next() >= q) break;
            beta /= q;
        }
        if (!isFinite(beta) || maxComponent(beta) <= 0) break;
        ray.o = offsetRayOrigin(hit.p, hit.pError, hit.ng, bs.wi);
        ray.d = bs.wi;
        ray.tMin = 0;
        ray.tMax = kInfinity;
        counters_.bounceRays.fetch_add(1, std::memory_order_relaxed);
    }
    return L;
}

void Renderer::renderTile(int x0, int y0, int x1, int y1, int s0, int s1, std::vector<RGB>& color,
                          std::vector<RGB>& albedo, PixelFirstHit* firstHits) const {
    const int w = settings_.width;
    uint64_t cameraRays = 0, dropped = 0;
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
            const size_t i = size_t(y) * w + x;
            RGB sum(0), asum(0);
            for (int s = s0; s < s1; ++s) {
                Rng rng = pixelSampleRng(settings_.seed, uint32_t(x), uint32_t(y), uint32_t(s));
                // The first sample goes through the pixel centre: its ids and depth are exact.
                const Vec2 jitter = s == 0 ? Vec2(0.5f) : Vec2(rng.next(), rng.next());
                const Vec2 lens(rng.next(), rng.next());
                const Ray r = camera_.generateRay(x + jitter.x, y + jitter.y, lens);
                ++cameraRays;
                PixelFirstHit first;
                RGB a(0);
                const RGB L = radiance(r, rng, s == 0 ? &first : nullptr, &a);
                if (s == 0) firstHits[i] = first;
                if (isFinite(L)) {
                    sum += glm::max(L, RGB(0));
                    asum += a;
                } else {
                    ++dropped; // counted and reported; never a NaN pixel
                }
            }
            color[i] = sum;
            albedo[i] = asum;
        }
    counters_.cameraRays.fetch_add(cameraRays, std::memory_order_relaxed);
    if (dropped) counters_.droppedSamples.fetch_add(dropped, std::memory_order_relaxed);
}

bool Renderer::renderPass(int samples, const std::atomic<bool>* cancel) {
    if (samples <= 0) return true;
    const int w = settings_.width, h = settings_.height;
    const int s0 = film_.samplesPerPixel(), s1 = s0 + samples;
    std::vector<RGB> color(film_.pixelCount()), albedo(film_.pixelCount());
    auto body = [&] {
        tbb::parallel_for(tbb::blocked_range2d<int>(0, h, 16, 0, w, 16),
                          [&](const tbb::blocked_range2d<int>& r) {
                              if (cancel && cancel->load(std::memory_order_relaxed)) return;
                              renderTile(r.cols().begin(), r.rows().begin(), r.cols().end(),
                                         r.rows().end(), s0, s1, color, albedo, film_.firstHits());
                          });
    };
    if (settings_.threads > 0) {
        tbb::task_arena arena(settings_.threads);
        arena.execute(body);
    } else {
        body();
    }
    if (cancel && cancel->load()) return false;
    RGB* c = film_.colorSum();
    RGB* a = film_.albedoSum();
    for (size_t i = 0; i < film_.pixelCount(); ++i) {
        c[i] += color[i];
        a[i] += albedo[i];
    }
    film_.setSamplesPerPixel(s1);
    if (counters_.droppedSamples.load())
        logOnce(LogLevel::Warning, "dropped-samples",
                "some samples were NaN or Inf and were dropped (see the render summary)");
    return true;
}

} // namespace dermis
