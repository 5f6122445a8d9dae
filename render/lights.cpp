#include "lights.h"

#include "core/log.h"
#include "shading/color.h"

namespace dermis {

// 1 - cos of the half-angle a sphere subtends, from the square of its sine: the Taylor form
// for small angles, where 1 - sqrt(1 - sin^2) rounds to 0 in float (a sphere farther than
// about 4000 radii) and the cone's pdf would be infinite.
static float sphereOneMinusCos(float sin2) {
    return sin2 < 1e-3f ? sin2 * (0.5f + 0.125f * sin2) : 1 - safeSqrt(1 - sin2);
}

// A light so small or far that its sampling pdf overflows float: its point limit, radiance
// times the solid angle it subtends, as a delta sample (false when that is nothing either).
// In double: the solid angle is below float's range, or flushed to zero with it.
static bool pointLimit(const RGB& radiance, double solidAngle, LightSample* s) {
    s->delta = true;
    s->pdf = 1;
    for (int c = 0; c < 3; ++c)
        s->radiance[c] = float(double(radiance[c]) * solidAngle);
    return isFinite(s->radiance) && maxComponent(s->radiance) > 0;
}

RGB LightDesc::radianceScale() const {
    RGB c = color * intensity * std::exp2(exposure);
    if (enableColorTemperature) c *= blackbodyColor(colorTemperature);
    return c;
}

Vec2 dirToLatLong(const Vec3& d) {
    const float phi = std::atan2(d.x, -d.z);
    const float theta = safeAcos(d.y);
    return Vec2(0.5f + phi / kTwoPi, theta / kPi);
}
Vec3 latLongToDir(Vec2 uv) {
    const float phi = (uv.x - 0.5f) * kTwoPi;
    const float theta = uv.y * kPi;
    const float s = std::sin(theta);
    return Vec3(s * std::sin(phi), std::cos(theta), -s * std::cos(phi));
}

bool Light::init(const LightDesc& d, std::string* why) {
    type_ = d.type;
    visibleToCamera_ = d.visibleToCamera;
    auto group = [&](int g, const char* what) {
        if (g >= -1 && g < kMaxLightGroups) return g;
        logWarning("light '" + d.name + "': " + what + " group " + std::to_string(g) +
                   " is not one of 0.." + std::to_string(kMaxLightGroups - 1) +
                   "; it links every placement");
        return -1;
    };
    lightGroup_ = group(d.lightLinkGroup, "light-link");
    shadowGroup_ = group(d.shadowLinkGroup, "shadow-link");
    if (!isFinite(d.transform) || !isAffine(d.transform)) {
        *why = "light '" + d.name + "': non-finite or projective transform; light ignored";
        return false;
    }
    xf_ = d.transform;
    inv_ = glm::inverse(xf_);
    if (!isFinite(inv_)) {
        *why = "light '" + d.name + "': singular transform; light ignored";
        return false;
    }
    radiance_ = d.radianceScale();
    if (!isFinite(radiance_) || maxComponent(radiance_) <= 0) {
        *why = "light '" + d.name + "': no energy (intensity, exposure or colour); light ignored";
        return false;
    }
    radiance_ = glm::max(radiance_, RGB(0));
    const Mat3 lin(xf_);
    center_ = Vec3(xf_[3]);
    switch (type_) {
    case LightType::Dome: {
        if (!d.texture.path.empty()) {
            Image img;
            const ImageReadResult r = readImage(d.texture.path, img);
            if (!r.ok) {
                logWarning(r.error + "; dome light '" + d.name + "' uses a constant colour");
            } else {
                std::string cs = d.texture.colorSpace;
                if (cs == "auto" || cs.empty()) cs = r.isFloat ? "lin_rec709" : "srgb_texture";
                const std::string err = ColorManager::instance().toSceneLinear(img, cs);
                if (!err.empty()) logWarning("dome light '" + d.name + "': " + err);
                int bad = 0;
                for (float& v : img.pixels)
                    if (!std::isfinite(v) || v < 0) {
                        v = 0;
                        ++bad;
                    }
                if (bad)
                    logWarning("dome light '" + d.name + "': " + std::to_string(bad) +
                               " NaN, Inf or negative texel value(s) set to 0");
                env_ = std::move(img);
                std::vector<float> w(size_t(env_.width) * env_.height);
                for (int y = 0; y < env_.height; ++y) {
                    const float s = std::sin(kPi * (y + 0.5f) / env_.height);
                    for (int x = 0; x < env_.width; ++x)
                        w[size_t(y) * env_.width + x] = luminance(env_.rgb(x, y)) * s + 1e-6f * s;
                }
                envDist_ = Distribution2D(w, env_.width, env_.height);
            }
        }
        power_ = luminance(radiance_) * (env_.empty() ? 1.0f : 1.0f) * kPi * 4;
        return true;
    }
    case LightType::Distant: {
        dir_ = safeNormalize(lin * Vec3(0, 0, 1), Vec3(0, 0, 1));
        const float half = std::clamp(d.angleDegrees, 0.0f, 180.0f) * 0.5f * kPi / 180.0f;
        cosMax_ = std::cos(half);
        // Below about 0.02 degrees cos(half) rounds to 1 in float: the cone would have no
        // solid angle and an infinite pdf, so such a light is a direction.
        delta_ = !(cosMax_ < 1.0f);
        const float solidAngle = kTwoPi * (1 - cosMax_);
        if (delta_) {
            // Irradiance = radianceScale at normal incidence.
        } else if (d.normalize) {
            radiance_ /= solidAngle;
        }
        power_ = luminance(delta_ ? radiance_ : radiance_ * solidAngle) * kPi;
        return true;
    }
    case LightType::Sphere: {
        const float s = std::cbrt(std::abs(glm::determinant(lin)));
        radius_ = std::max(0.0f, d.radius) * s;
        delta_ = radius_ <= 0;
        area_ = 4 * kPi * radius_ * radius_;
        if (d.normalize && area_ > 0) radiance_ /= area_;
        // A point light: radianceScale is its radiant intensity.
        power_ = luminance(radiance_) * (delta_ ? 4 * kPi : area_ * kPi);
        return true;
    }
    case LightType::Rect:
    case LightType::Disk: {
        axisX_ = lin * Vec3(1, 0, 0);
        axisY_ = lin * Vec3(0, 1, 0);
        normal_ = safeNormalize(glm::cross(axisX_, axisY_), Vec3(0, 0, 1)); // emits along -z
        normal_ = -normal_;
        if (type_ == LightType::Rect) {
            halfW_ = 0.5f * std::max(0.0f, d.width);
            halfH_ = 0.5f * std::max(0.0f, d.height);
            area_ = 4 * halfW_ * halfH_ * glm::length(glm::cross(axisX_, axisY_));
        } else {
            radius_ = std::max(0.0f, d.radius);
            area_ = kPi * radius_ * radius_ * glm::length(glm::cross(axisX_, axisY_));
        }
        break;
    }
    case LightType::Cylinder: {
        axisX_ = lin * Vec3(1, 0, 0);
        const float sr =
            std::sqrt(std::abs(glm::determinant(lin)) / std::max(glm::length(axisX_), 1e-20f));
        radius_ = std::max(0.0f, d.radius) * sr;
        halfLen_ = 0.5f * std::max(0.0f, d.length) * glm::length(axisX_);
        axisX_ = safeNormalize(axisX_, Vec3(1, 0, 0));
        area_ = kTwoPi * radius_ * 2 * halfLen_;
        break;
    }
    }
    if (!(area_ > 0) || !std::isfinite(area_)) {
        *why = "light '" + d.name + "': zero or non-finite size; light ignored";
        return false;
    }
    if (d.normalize) radiance_ /= area_;
    power_ = luminance(radiance_) * area_ * kPi;
    return true;
}

RGB Light::domeRadiance(const Vec3& dirWorld) const {
    if (env_.empty()) return radiance_;
    const Vec3 dl = safeNormalize(Mat3(inv_) * dirWorld, Vec3(0, 1, 0));
    const Vec2 uv = dirToLatLong(dl);
    const int x = std::clamp(int(uv.x * env_.width), 0, env_.width - 1);
    const int y = std::clamp(int(uv.y * env_.height), 0, env_.height - 1);
    return radiance_ * env_.rgb(x, y);
}

float Light::domePdf(const Vec3& dirWorld) const {
    if (env_.empty() || !envDist_.valid()) return uniformSpherePdf();
    const Vec3 dl = safeNormalize(Mat3(inv_) * dirWorld, Vec3(0, 1, 0));
    const Vec2 uv = dirToLatLong(dl);
    const float s = std::sin(uv.y * kPi);
    if (s <= 1e-6f) return 0;
    // Directions are in light space; a rotation keeps solid angles, a scale is normalised away.
    return envDist_.pdf(uv) / (2 * kPi * kPi * s);
}

RGB Light::evalEnvironment(const Vec3& dir, float* pdf) const {
    *pdf = 0;
    if (type_ == LightType::Dome) {
        *pdf = domePdf(dir);
        return domeRadiance(dir);
    }
    if (type_ == LightType::Distant && !delta_) {
        if (glm::dot(dir, dir_) >= cosMax_) {
            *pdf = uniformConePdf(cosMax_);
            return radiance_;
        }
    }
    return RGB(0);
}

bool Light::sample(const Vec3& p, Vec2 u, LightSample* s) const {
    s->delta = delta_;
    switch (type_) {
    case LightType::Dome: {
        if (env_.empty() || !envDist_.valid()) {
            s->wi = sampleUniformSphere(u);
            s->pdf = uniformSpherePdf();
            s->radiance = radiance_;
        } else {
            float mapPdf = 0;
            const Vec2 uv = envDist_.sample(u, &mapPdf);
            const Vec3 dl = latLongToDir(uv);
            s->wi = safeNormalize(Mat3(xf_) * dl, dl);
            const float sn = std::sin(uv.y * kPi);
            if (sn <= 1e-6f || mapPdf <= 0) return false;
            s->pdf = mapPdf / (2 * kPi * kPi * sn);
            s->radiance = domeRadiance(s->wi);
        }
        s->distance = kInfinity;
        return true;
    }
    case LightType::Distant: {
        s->distance = kInfinity;
        s->radiance = radiance_;
        if (delta_) {
            s->wi = dir_;
            s->pdf = 1;
        } else {
            s->wi = Frame(dir_).toWorld(sampleUniformCone(u, cosMax_));
            s->pdf = uniformConePdf(cosMax_);
        }
        return true;
    }
    case LightType::Sphere: {
        const Vec3 toC = center_ - p;
        const float d2 = glm::dot(toC, toC);
        if (delta_) {
            // Too far for float (a fuzzed point at 3e38): its light is 0, its direction NaN.
            if (!(d2 > 0) || !(d2 < kInfinity)) return false;
            s->distance = std::sqrt(d2);
            s->wi = toC / s->distance;
            s->radiance = radiance_ / d2; // intensity / distance^2, with pdf 1
            s->pdf = 1;
            return true;
        }
        if (d2 <= radius_ * radius_) return false; // inside the light
        if (!(d2 < kInfinity)) return false;       // so far that it subtends nothing
        const float oneMinusCos = sphereOneMinusCos(radius_ * radius_ / d2);
        const float solidAngle = kTwoPi * oneMinusCos;
        const Vec3 axis = toC / std::sqrt(d2);
        const Vec3 w = Frame(axis).toWorld(sampleUniformCone(u, 1 - oneMinusCos));
        // Distance to the sphere along w.
        const float b = glm::dot(w, toC);
        const float disc = b * b - (d2 - radius_ * radius_);
        s->wi = w;
        s->distance = b - safeSqrt(disc);
        s->radiance = radiance_;
        s->pdf = 1 / solidAngle;
        if (!std::isfinite(s->pdf) &&
            !pointLimit(radiance_, kPi * double(radius_) * radius_ / d2, s)) // pi sin^2
            return false;
        return s->distance > 0;
    }
    case LightType::Rect:
    case LightType::Disk:
    case LightType::Cylinder: {
        Vec3 q, nq;
        if (type_ == LightType::Rect) {
            q = center_ + axisX_ * ((2 * u.x - 1) * halfW_) + axisY_ * ((2 * u.y - 1) * halfH_);
            nq = normal_;
        } else if (type_ == LightType::Disk) {
            const Vec2 dsk = sampleConcentricDisk(u) * radius_;
            q = center_ + axisX_ * dsk.x + axisY_ * dsk.y;
            nq = normal_;
        } else {
            const Frame f(axisX_);
            const float phi = kTwoPi * u.y;
            const Vec3 radial = f.t * std::cos(phi) + f.b * std::sin(phi);
            q = center_ + axisX_ * ((2 * u.x - 1) * halfLen_) + radial * radius_;
            nq = radial;
        }
        const Vec3 toQ = q - p;
        const float d2 = glm::dot(toQ, toQ);
        if (!(d2 > 0) || !(d2 < kInfinity)) return false;
        const float dist = std::sqrt(d2);
        s->wi = toQ / dist;
        const float cosL = -glm::dot(nq, s->wi);
        if (cosL <= 0) return false; // one-sided emitters
        s->distance = dist;
        s->radiance = radiance_;
        s->pdf = d2 / (cosL * area_);
        return std::isfinite(s->pdf) || pointLimit(radiance_, double(cosL) * area_ / d2, s);
    }
    }
    return false;
}

bool Light::intersect(const Vec3& o, const Vec3& d, float tMax, float* tOut, RGB* rad,
                      float* pdf) const {
    if (delta_ || isEnvironment()) return false;
    float t = kInfinity;
    Vec3 nq;
    switch (type_) {
    case LightType::Sphere: {
        const Vec3 oc = o - center_;
        const float b = glm::dot(oc, d);
        const float c = glm::dot(oc, oc) - radius_ * radius_;
        const float disc = b * b - c;
        if (disc < 0 || c <= 0) return false;
        t = -b - std::sqrt(disc);
        if (!(t > 0) || t >= tMax) return false;
        const float d2 = glm::dot(oc, oc);
        *pdf = 1 / (kTwoPi * sphereOneMinusCos(radius_ * radius_ / d2));
        *tOut = t;
        *rad = radiance_;
        return true;
    }
    case LightType::Rect:
    case LightType::Disk: {
        const float denom = glm::dot(normal_, d);
        if (denom >= 0) return false; // back side does not emit
        t = glm::dot(center_ - o, normal_) / denom;
        if (!(t > 0) || t >= tMax) return false;
        const Vec3 q = o + t * d - center_;
        const float x = glm::dot(q, axisX_) / glm::dot(axisX_, axisX_);
        const float y = glm::dot(q, axisY_) / glm::dot(axisY_, axisY_);
        if (type_ == LightType::Rect) {
            if (std::abs(x) > halfW_ || std::abs(y) > halfH_) return false;
        } else if (x * x + y * y > radius_ * radius_) {
            return false;
        }
        nq = normal_;
        break;
    }
    case LightType::Cylinder: {
        const Vec3 oc = o - center_;
        const Vec3 op = oc - axisX_ * glm::dot(oc, axisX_);
        const Vec3 dp = d - axisX_ * glm::dot(d, axisX_);
        const float a = glm::dot(dp, dp), b = glm::dot(op, dp),
                    c = glm::dot(op, op) - radius_ * radius_;
        const float disc = b * b - a * c;
        if (a <= 0 || disc < 0 || c <= 0) return false;
        t = (-b - std::sqrt(disc)) / a;
        if (!(t > 0) || t >= tMax) return false;
        const Vec3 q = oc + t * d;
        if (std::abs(glm::dot(q, axisX_)) > halfLen_) return false;
        nq = safeNormalize(q - axisX_ * glm::dot(q, axisX_), Vec3(0, 1, 0));
        break;
    }
    default:
        return false;
    }
    const float cosL = -glm::dot(nq, d);
    if (cosL <= 0) return false;
    *tOut = t;
    *rad = radiance_;
    *pdf = t * t / (cosL * area_);
    return true;
}

void LightSet::build(const std::vector<LightDesc>& descs) {
    lights_.clear();
    for (const LightDesc& d : descs) {
        Light l;
        std::string why;
        if (l.init(d, &why))
            lights_.push_back(std::move(l));
        else
            logWarning(why);
    }
    // Select by power, with a floor so that no light starves.
    prob_.assign(lights_.size(), 0);
    double total = 0;
    for (const Light& l : lights_)
        total += std::max(l.power(), 0.0f);
    for (size_t i = 0; i < lights_.size(); ++i) {
        const double share = total > 0 ? lights_[i].power() / total : 1.0 / lights_.size();
        prob_[i] = float(0.5 * share + 0.5 / lights_.size());
    }
    cdf_.assign(lights_.size() + 1, 0);
    for (size_t i = 0; i < lights_.size(); ++i)
        cdf_[i + 1] = cdf_[i] + prob_[i];
    if (!lights_.empty()) cdf_.back() = 1.0f + 1e-6f;
}

bool LightSet::sample(const Vec3& p, float uLight, Vec2 u, LightSample* out) const {
    if (lights_.empty()) return false;
    size_t i = 0;
    while (i + 1 < lights_.size() && uLight >= cdf_[i + 1])
        ++i;
    if (!lights_[i].sample(p, u, out)) return false;
    out->pdf *= prob_[i];
    out->light = int(i);
    return out->pdf > 0 && isFinite(out->radiance);
}

} // namespace dermis
