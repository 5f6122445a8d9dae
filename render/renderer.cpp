#include "renderer.h"

#include "dipole_method.h"
#include "hybrid_method.h"
#include "random_walk.h"

#include "core/log.h"
#include "core/rng.h"

#include <tbb/blocked_range2d.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>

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
    if (!s.crop.empty() &&
        (s.crop.x0 < 0 || s.crop.y0 < 0 || s.crop.x1 > s.width || s.crop.y1 > s.height)) {
        note("crop window [" + std::to_string(s.crop.x0) + ", " + std::to_string(s.crop.x1) +
             ") x [" + std::to_string(s.crop.y0) + ", " + std::to_string(s.crop.y1) +
             ") is not inside the " + std::to_string(s.width) + "x" + std::to_string(s.height) +
             " image: the whole image is rendered");
        s.crop = {};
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
    const auto t0 = std::chrono::steady_clock::now();
    if (settings_.crop.empty()) settings_.crop = {0, 0, settings_.width, settings_.height};
    // The modes the scene's materials render in: only those get a method (and its set-up).
    bool used[kShadingModeCount] = {};
    for (int i = -1; i < world_.materialCount(); ++i)
        used[int(settings_.shading.modeFor(world_.material(i)))] = true;
    ModeTable modes;
    if (used[int(ShadingMode::SssRandomWalk)]) {
        for (const std::string& name : world_.openSkinMeshes())
            logOnce(LogLevel::Warning, "open:" + name,
                    "mesh '" + name +
                        "' is not closed: the random walk can leave it through its "
                        "open boundary, so its subsurface light is too dark near the opening");
        methods_.push_back(
            std::make_unique<RandomWalkMethod>(world_, settings_.shading.normalMapChoice));
        modes.method[int(ShadingMode::SssRandomWalk)] = methods_.back().get();
    }
    if (used[int(ShadingMode::SssDipole)]) {
        // Skin in the dipole mode that the irradiance pass meets is a diffuse surface of its
        // albedo.
        methods_.push_back(std::make_unique<DipoleMethod>(
            world_, buildIrradianceCache(ShadingMode::SssDipole, ShadingMode::Geometry,
                                         settings_.dipole, modes)));
        dipole_ = static_cast<const DipoleMethod*>(methods_.back().get());
        modes.method[int(ShadingMode::SssDipole)] = dipole_;
    }
    if (used[int(ShadingMode::Hybrid)]) {
        // Hybrid skin that its pass meets is wavelength skin (all of its light local).
        methods_.push_back(std::make_unique<HybridMethod>(
            world_,
            buildIrradianceCache(ShadingMode::Hybrid, ShadingMode::Wavelength,
                                 settings_.hybrid.cache, modes),
            settings_.hybrid.nearRadiusMm));
        hybrid_ = static_cast<const HybridMethod*>(methods_.back().get());
        modes.method[int(ShadingMode::Hybrid)] = hybrid_;
    }
    tracer_ = std::make_unique<PathTracer>(world_, settings_, modes, camera_.pixelSpreadAngle(),
                                           camera_.forward());
    setupSeconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string Renderer::setupReport() const {
    std::string out;
    auto cacheLine = [&](const char* mode, const DipoleCache& c) {
        out += fmt("%s: irradiance cache of %zu samples (%zu at the fine spacing) in %.2f s\n",
                   mode, c.stats().samples, c.stats().focusSamples, c.stats().seconds);
    };
    if (dipole_) cacheLine("sss-dipole", dipole_->cache());
    if (hybrid_) {
        cacheLine("hybrid", hybrid_->cache());
        out += fmt("hybrid: far irradiance at the samples in %.2f s, %.1f MB\n",
                   hybrid_->precomputeSeconds(), double(hybrid_->fieldBytes()) / (1 << 20));
    }
    return out;
}

Renderer::~Renderer() = default;

std::unique_ptr<DipoleCache> Renderer::buildIrradianceCache(ShadingMode mode,
                                                            ShadingMode passShadeAs,
                                                            const DipoleSettings& settings,
                                                            const ModeTable& modes) {
    // The pass traces with the methods built so far; the materials in `mode` are shaded as
    // `passShadeAs` (their cache does not exist yet).
    ModeTable passModes = modes;
    passModes.shadeAs[int(mode)] = passShadeAs;
    const PathTracer pass(world_, settings_, passModes, 0, camera_.forward());
    const int lightRays = std::clamp(settings.irradianceRays, 0, 4096);
    const int bounceRays = std::clamp(settings.bounceRays, 0, 4096);
    const bool indirect = settings.indirect;
    // What the camera sees of that skin (a coarse grid of camera rays): the samples are dense
    // within the focus radius of it.
    std::vector<Vec3> focus;
    constexpr int kFocusGrid = 48;
    for (int j = 0; j < kFocusGrid; ++j)
        for (int i = 0; i < kFocusGrid; ++i) {
            const Ray r =
                camera_.generateRay((i + 0.5f) * settings_.width / kFocusGrid,
                                    (j + 0.5f) * settings_.height / kFocusGrid, Vec2(0.5f));
            SurfaceHit hit;
            if (world_.intersect(r, &hit) &&
                settings_.shading.modeFor(world_.material(hit.material)) == mode)
                focus.push_back(hit.p);
        }
    auto cache = std::make_unique<DipoleCache>(
        world_, settings,
        [&pass, lightRays, bounceRays, indirect](const SurfaceHit& at, Rng& rng, PathCounters& c) {
            LayerIrradiance e;
            e.irradiance =
                pass.layerIrradiance(at, rng, lightRays, bounceRays, indirect, c, &e.albedo);
            return e;
        },
        settings_.seed,
        [this, mode](int material) {
            return settings_.shading.modeFor(world_.material(material)) == mode;
        },
        focus);
    counters_ += cache->stats().counters;
    return cache;
}

const DipoleCache* Renderer::dipoleCache() const {
    return dipole_ ? &dipole_->cache() : nullptr;
}

int Renderer::passSize() const {
    // Small passes first for a fast first image, then larger ones for throughput.
    const int done = film_.samplesPerPixel();
    return std::clamp(done, 1, 16);
}

Ray Renderer::cameraSample(int x, int y, int s, Rng* rng) const {
    *rng = pixelSampleRng(settings_.seed, uint32_t(x), uint32_t(y), uint32_t(s));
    // The first sample goes through the pixel centre: its ids and depth are exact.
    const Vec2 jitter = s == 0 ? Vec2(0.5f) : Vec2(rng->next(), rng->next());
    const Vec2 lens(rng->next(), rng->next());
    return camera_.generateRay(x + jitter.x, y + jitter.y, lens);
}

RGB Renderer::pixelSample(int x, int y, int s, PathCounters& counters, FirstHit* first, RGB* albedo,
                          std::string* log) const {
    Rng rng;
    const Ray r = cameraSample(x, y, s, &rng);
    ++counters.cameraRays;
    return tracer_->cameraRadiance(r, rng, counters, first, albedo, log);
}

RGB Renderer::debugSample(int x, int y, int sample, std::string* log) const {
    PathCounters counters;
    FirstHit first;
    RGB albedo(0);
    return pixelSample(x, y, sample, counters, sample == 0 ? &first : nullptr, &albedo, log);
}

void Renderer::renderTile(int x0, int y0, int x1, int y1, int stride, int s0, int s1, RGB* color,
                          RGB* albedo, Film* target, PathCounters& counters) const {
    const int w = target->width(), ox = settings_.crop.x0, oy = settings_.crop.y0;
    PixelFirstHit* aovs = target->firstHits();
    PixelHitLocation* locations = target->hitLocations();
    for (int y = y0; y < y1; y += stride)
        for (int x = x0; x < x1; x += stride) {
            const size_t i = size_t((y - oy) / stride) * w + size_t((x - ox) / stride);
            RGB sum(0), asum(0);
            // A pixel's camera rays are traced together (Embree's packets: they are coherent),
            // then each path goes on from its hit.
            constexpr int kBatch = 16;
            for (int b0 = s0; b0 < s1; b0 += kBatch) {
                const int n = std::min(kBatch, s1 - b0);
                Ray rays[kBatch];
                Rng rngs[kBatch];
                SurfaceHit hits[kBatch];
                bool found[kBatch];
                for (int k = 0; k < n; ++k)
                    rays[k] = cameraSample(x, y, b0 + k, &rngs[k]);
                counters.cameraRays += uint64_t(n);
                world_.intersectCoherent(rays, n, hits, found);
                FirstHit first;
                RGB L[kBatch], a[kBatch];
                PathTracer::DeferredShadow shadows[kBatch];
                for (int k = 0; k < n; ++k) {
                    a[k] = RGB(0);
                    const PathTracer::TracedHit traced{found[k], &hits[k]};
                    L[k] =
                        tracer_->cameraRadiance(rays[k], traced, rngs[k], counters,
                                                b0 + k == 0 ? &first : nullptr, &a[k], &shadows[k]);
                }
                if (b0 == 0) {
                    aovs[i] = first.aovs;
                    if (locations) locations[i] = first.location;
                }
                // The first hits' shadow rays, together too: they leave nearby points, mostly
                // towards the same lights.
                Ray shadowRays[kBatch];
                uint64_t tags[kBatch];
                bool occluded[kBatch];
                int shadowOf[kBatch], pending = 0;
                for (int k = 0; k < n; ++k)
                    if (shadows[k].pending) {
                        shadowRays[pending] = shadows[k].ray;
                        tags[pending] = shadows[k].sourceTag;
                        shadowOf[pending++] = k;
                    }
                world_.occludedCoherent(shadowRays, pending, occluded, tags);
                for (int j = 0; j < pending; ++j)
                    if (!occluded[j]) L[shadowOf[j]] += shadows[shadowOf[j]].contribution;
                for (int k = 0; k < n; ++k) {
                    // Never a NaN pixel, and never silently: both are counted and reported.
                    if (!acceptSample(L[k], counters)) continue;
                    sum += L[k];
                    asum += a[k];
                }
            }
            color[i] = sum;
            albedo[i] = asum;
        }
}

bool Renderer::tracePixels(int stride, int s0, int s1, RGB* color, RGB* albedo, Film* target,
                           PathCounters* counters, const std::atomic<bool>* cancel) const {
    const PixelWindow& win = settings_.crop;
    const int rows = (win.height() + stride - 1) / stride,
              cols = (win.width() + stride - 1) / stride;
    tbb::enumerable_thread_specific<PathCounters> perThread;
    auto body = [&] {
        tbb::parallel_for(tbb::blocked_range2d<int>(0, rows, 16, 0, cols, 16),
                          [&](const tbb::blocked_range2d<int>& r) {
                              if (cancel && cancel->load(std::memory_order_relaxed)) return;
                              renderTile(win.x0 + r.cols().begin() * stride,
                                         win.y0 + r.rows().begin() * stride,
                                         std::min(win.x0 + r.cols().end() * stride, win.x1),
                                         std::min(win.y0 + r.rows().end() * stride, win.y1), stride,
                                         s0, s1, color, albedo, target, perThread.local());
                          });
    };
    if (settings_.threads > 0) {
        tbb::task_arena arena(settings_.threads);
        arena.execute(body);
    } else {
        body();
    }
    if (cancel && cancel->load()) return false;
    for (const PathCounters& c : perThread)
        *counters += c;
    return true;
}

Image primvarAov(const World& world, const Film& film, int slot) {
    Image img(film.width(), film.height(), 4);
    const PixelHitLocation* at = film.hitLocations();
    if (!at) return img;
    for (size_t i = 0; i < film.pixelCount(); ++i) {
        if (at[i].instance < 0 || at[i].instance >= world.instanceCount()) continue;
        SurfaceHit hit;
        hit.instance = at[i].instance;
        hit.triangle = at[i].triangle;
        hit.b1 = at[i].b1;
        hit.b2 = at[i].b2;
        Vec4 v(0);
        world.primvarsAt(hit).read(slot, &v);
        for (int c = 0; c < 4; ++c)
            img.pixels[i * 4 + size_t(c)] = v[c];
    }
    return img;
}

int previewBlockSize(int width, int height) {
    int block = 1;
    while (block < 8 && std::max(width, height) / (2 * block) >= 128)
        block *= 2;
    return block;
}

bool Renderer::renderPreview(int block, Film* out, const std::atomic<bool>* cancel) const {
    block = std::max(block, 1);
    const PixelWindow& win = settings_.crop;
    out->setKeepHitLocations(settings_.keepHitLocations);
    out->resize((win.width() + block - 1) / block, (win.height() + block - 1) / block);
    out->setOrigin(win.x0, win.y0);
    out->setBlock(block);
    PathCounters counters; // the first pass traces these samples again, and counts them
    if (!tracePixels(block, 0, 1, out->colorSum(), out->albedoSum(), out, &counters, cancel))
        return false;
    out->setSamplesPerPixel(1);
    return true;
}

bool Renderer::renderPass(int samples, const std::atomic<bool>* cancel) {
    if (samples <= 0) return true;
    if (film_.pixelCount() == 0) {
        film_.setKeepHitLocations(settings_.keepHitLocations);
        film_.resize(settings_.crop.width(), settings_.crop.height());
        film_.setOrigin(settings_.crop.x0, settings_.crop.y0);
        passColor_.resize(film_.pixelCount());
        passAlbedo_.resize(film_.pixelCount());
    }
    const int s0 = film_.samplesPerPixel(), s1 = s0 + samples;
    PathCounters pass;
    if (!tracePixels(1, s0, s1, passColor_.data(), passAlbedo_.data(), &film_, &pass, cancel))
        return false;
    counters_ += pass;
    RGB* c = film_.colorSum();
    RGB* a = film_.albedoSum();
    for (size_t i = 0; i < film_.pixelCount(); ++i) {
        c[i] += passColor_[i];
        a[i] += passAlbedo_[i];
    }
    film_.setSamplesPerPixel(s1);
    if (pass.nonFiniteSamples || pass.negativeSamples)
        logOnce(LogLevel::Warning, "bad-samples",
                "some samples were NaN, infinite or negative: dropped or clamped, and counted "
                "(see the render summary); this is a defect, please report the scene");
    return true;
}

} // namespace dermis
