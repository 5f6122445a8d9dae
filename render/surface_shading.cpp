#include "surface_shading.h"

namespace dermis {

ShadingContext makeShadingContext(const World& world, const SurfaceHit& hit, const Vec3& wo,
                                  float coneWidth) {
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
    ctx.normalToWorld = world.normalMatrix(hit.instance);
    ctx.uv = hit.uv;
    ctx.uvFootprint = coneWidth * hit.uvPerWorld;
    ctx.primvars = world.primvarsAt(hit);
    return ctx;
}

void shadeHit(const World& world, const SurfaceHit& hit, const ShadingContext& ctx,
              ShadingMode mode, NormalMapChoice normalMap, ShadedSurface* out) {
    const MaterialDesc& mat = world.material(hit.material);
    ShadingOptions options;
    options.mode = mode;
    options.normalMapChoice = normalMap;
    shadeSurface(mat, world.textures(), world.textureHandles(), ctx, options, out,
                 world.materialRuntime(hit.material));
}

} // namespace dermis
