#include "translate.h"

#include "render/camera.h"
#include "render/primitives.h"

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <numeric>
#include <set>

namespace dermis::hydra {

namespace {

// ---------------------------------------------------------------------------
// Parameter values

std::string typeName(const ParamValue& v) {
    struct Visitor {
        std::string operator()(std::monostate) const { return "empty"; }
        std::string operator()(bool) const { return "bool"; }
        std::string operator()(int) const { return "int"; }
        std::string operator()(float) const { return "float"; }
        std::string operator()(const Vec2&) const { return "float2"; }
        std::string operator()(const Vec3&) const { return "float3"; }
        std::string operator()(const Vec4&) const { return "float4"; }
        std::string operator()(const std::string&) const { return "string"; }
        std::string operator()(const AssetPath&) const { return "asset"; }
        std::string operator()(const UnsupportedValue& u) const { return u.typeName; }
    };
    return std::visit(Visitor(), v);
}

// Conversions accept the types authors actually use for a role (an int for a
// float, a float broadcast to a colour) and nothing that would be a guess.
bool asFloat(const ParamValue& v, float* out) {
    if (auto f = std::get_if<float>(&v))
        *out = *f;
    else if (auto i = std::get_if<int>(&v))
        *out = float(*i);
    else if (auto b = std::get_if<bool>(&v))
        *out = *b ? 1.0f : 0.0f;
    else
        return false;
    return std::isfinite(*out);
}
bool asBool(const ParamValue& v, bool* out) {
    if (auto b = std::get_if<bool>(&v))
        *out = *b;
    else if (auto i = std::get_if<int>(&v))
        *out = *i != 0;
    else if (auto f = std::get_if<float>(&v))
        *out = *f != 0;
    else
        return false;
    return true;
}
bool asVec2(const ParamValue& v, Vec2* out) {
    if (auto p = std::get_if<Vec2>(&v))
        *out = *p;
    else
        return false;
    return isFinite(*out);
}
bool asColor(const ParamValue& v, Vec3* out) {
    if (auto p = std::get_if<Vec3>(&v))
        *out = *p;
    else if (auto q = std::get_if<Vec4>(&v))
        *out = Vec3(*q);
    else if (auto f = std::get_if<float>(&v))
        *out = Vec3(*f);
    else
        return false;
    return isFinite(*out);
}
bool asVec4(const ParamValue& v, Vec4* out) {
    if (auto p = std::get_if<Vec4>(&v))
        *out = *p;
    else if (auto q = std::get_if<Vec3>(&v))
        *out = Vec4(*q, 1.0f);
    else if (auto f = std::get_if<float>(&v))
        *out = Vec4(*f);
    else
        return false;
    return std::isfinite(out->x) && std::isfinite(out->y) && std::isfinite(out->z) &&
           std::isfinite(out->w);
}
// A primvar reader's fallback of any numeric type, laid out as PrimvarSet's values are.
bool asPrimvarValue(const ParamValue& v, Vec4* out) {
    float f;
    if (auto p = std::get_if<Vec2>(&v))
        *out = Vec4(*p, 0, 0);
    else if (auto q = std::get_if<Vec3>(&v))
        *out = Vec4(*q, 0);
    else if (auto r = std::get_if<Vec4>(&v))
        *out = *r;
    else if (asFloat(v, &f))
        *out = Vec4(f);
    else
        return false;
    return isFinite(*out);
}
bool asString(const ParamValue& v, std::string* out) {
    if (auto s = std::get_if<std::string>(&v))
        *out = *s;
    else
        return false;
    return true;
}

// Looks up `name` in `params`: the converted value, or `def` when absent or
// unusable (then with a message naming what was wrong).
template <class T, class Convert>
T lookup(const std::map<std::string, ParamValue>& params, const std::string& name, T def,
         Convert convert, const char* expected, const std::string& where,
         std::vector<std::string>* warnings) {
    auto it = params.find(name);
    if (it == params.end() || std::holds_alternative<std::monostate>(it->second)) return def;
    T v;
    if (convert(it->second, &v)) return v;
    warnings->push_back(where + ": input '" + name + "' is " + typeName(it->second) + ", not " +
                        expected + " (or not finite); using the default");
    return def;
}

// ---------------------------------------------------------------------------
// Material networks

// Image formats that store only non-negative integers (no signed normals).
bool isIntegerImage(const std::string& path) {
    std::string ext = path.substr(path.find_last_of('.') + 1);
    for (char& c : ext)
        c = char(std::tolower(static_cast<unsigned char>(c)));
    return ext == "png" || ext == "jpg" || ext == "jpeg" || ext == "tga" || ext == "bmp";
}

class NetworkTranslator {
  public:
    NetworkTranslator(const NetworkDesc& net, MaterialResult* out) : net_(net), out_(*out) {}

    void run() {
        MaterialDesc& m = out_.material;
        m = MaterialDesc::fallback();
        m.name = net_.name;
        m.tintByVertexColor = false; // a bound material ignores displayColor
        auto it = net_.nodes.find(net_.surface);
        if (net_.surface.empty() || it == net_.nodes.end()) {
            warn("no surface shader; using the fallback material");
            return;
        }
        const ShaderNode& s = it->second;
        surfacePath_ = it->first;
        if (s.id != "UsdPreviewSurface") {
            warn("surface shader '" + surfacePath_ + "' is '" + s.id +
                 "', not a UsdPreviewSurface; using the fallback material");
            return;
        }
        surface_ = &s;
        m.diffuseColor = color("diffuseColor", RGB(0.18f));
        m.emissiveColor = color("emissiveColor", RGB(0));
        m.useSpecularWorkflow = flag("useSpecularWorkflow", false);
        m.specularColor = color("specularColor", RGB(0));
        m.metallic = scalar("metallic", 0);
        m.roughness = scalar("roughness", 0.5f);
        m.clearcoat = scalar("clearcoat", 0);
        m.clearcoatRoughness = scalar("clearcoatRoughness", 0.01f);
        m.opacity = scalar("opacity", 1);
        m.opacityThreshold = constant("opacityThreshold", 0);
        m.ior = scalar("ior", 1.5f);
        m.normal = normal("normal");
        translateDisplacement();
        if (s.connections.count("occlusion")) warn("input 'occlusion' is not supported; ignored");
        translateSkin();
        out_.valid = true;
    }

  private:
    void warn(const std::string& msg) {
        out_.warnings.push_back("material '" + net_.name + "': " + msg);
    }
    std::string where() const {
        return "material '" + net_.name + "', shader '" + surfacePath_ + "'";
    }

    bool authored(const std::string& name) const {
        return surface_->params.count(name) || surface_->connections.count(name);
    }
    float constant(const std::string& name, float def) {
        return lookup(surface_->params, name, def, asFloat, "a float", where(), &out_.warnings);
    }
    bool flag(const std::string& name, bool def) {
        return lookup(surface_->params, name, def, asBool, "a bool or int", where(),
                      &out_.warnings);
    }
    std::string token(const std::string& name, const std::string& def) {
        return lookup(surface_->params, name, def, asString, "a token or string", where(),
                      &out_.warnings);
    }

    // The upstream node of a connected input: a UsdUVTexture gives a texture, a primvar
    // reader the mesh's primvar; anything else its constant fallback.
    const ShaderNode* upstream(const std::string& input, const Connection** conn) {
        auto c = surface_->connections.find(input);
        if (c == surface_->connections.end()) return nullptr;
        *conn = &c->second;
        auto n = net_.nodes.find(c->second.node);
        if (n == net_.nodes.end()) {
            warn("input '" + input + "' is connected to a missing node '" + c->second.node +
                 "'; using its value");
            return nullptr;
        }
        return &n->second;
    }

    void unsupportedUpstream(const std::string& input, const ShaderNode& n) {
        warn("input '" + input + "' is connected to a '" + n.id +
             "' node, which Dermis cannot evaluate per point; using the node's fallback or the "
             "input's value");
    }

    FloatInput scalar(const std::string& name, float def) {
        FloatInput in;
        in.value = constant(name, def);
        const Connection* conn = nullptr;
        const ShaderNode* up = upstream(name, &conn);
        if (!up) return in;
        if (up->id == "UsdUVTexture") {
            static const std::map<std::string, int> channels = {
                {"r", 0}, {"g", 1}, {"b", 2}, {"a", 3}};
            auto ch = channels.find(conn->output);
            if (ch == channels.end())
                warn("input '" + name + "' reads output '" + conn->output + "' of '" + conn->node +
                     "'; a float input reads r, g, b or a: using r");
            in.texture = texture(conn->node, *up, name);
            in.channel = ch == channels.end() ? 0 : ch->second;
            if (in.texture < 0) in.value = textureFallback(*up)[in.channel];
        } else if (isPrimvarReader(*up)) {
            Vec4 fallback;
            in.primvar = primvarReader(conn->node, *up, &fallback);
            in.value = fallback.x;
        } else {
            unsupportedUpstream(name, *up);
            float f;
            auto fb = up->params.find("fallback");
            if (fb != up->params.end() && asFloat(fb->second, &f)) in.value = f;
        }
        return in;
    }

    ColorInput color(const std::string& name, RGB def) {
        ColorInput in;
        in.value =
            lookup(surface_->params, name, def, asColor, "a color3f", where(), &out_.warnings);
        const Connection* conn = nullptr;
        const ShaderNode* up = upstream(name, &conn);
        if (!up) return in;
        if (up->id == "UsdUVTexture") {
            if (conn->output != "rgb" && conn->output != "rgba")
                warn("input '" + name + "' reads output '" + conn->output + "' of '" + conn->node +
                     "'; a colour input reads rgb: using rgb");
            in.texture = texture(conn->node, *up, name);
            if (in.texture < 0) in.value = RGB(textureFallback(*up));
        } else if (isPrimvarReader(*up)) {
            Vec4 fallback;
            in.primvar = primvarReader(conn->node, *up, &fallback);
            in.value = RGB(fallback);
        } else {
            unsupportedUpstream(name, *up);
            Vec3 c;
            auto fb = up->params.find("fallback");
            if (fb != up->params.end() && asColor(fb->second, &c)) in.value = c;
        }
        return in;
    }

    // The readers of numeric primvars (UsdPrimvarReader_string and _matrix are not).
    static bool isPrimvarReader(const ShaderNode& n) {
        static const std::set<std::string> ids = {
            "UsdPrimvarReader_float",  "UsdPrimvarReader_float2", "UsdPrimvarReader_float3",
            "UsdPrimvarReader_float4", "UsdPrimvarReader_int",    "UsdPrimvarReader_normal",
            "UsdPrimvarReader_point",  "UsdPrimvarReader_vector"};
        return ids.count(n.id) > 0;
    }

    // A primvar reader on an input: the mesh's primvar `varname` at each point, the reader's
    // fallback on meshes without it. Its index in MaterialResult::primvars; -1 (the input is
    // the fallback) without a varname.
    int primvarReader(const std::string& path, const ShaderNode& reader, Vec4* fallback) {
        const std::string here = "material '" + net_.name + "', reader '" + path + "'";
        *fallback = lookup(reader.params, "fallback", Vec4(0), asPrimvarValue, "a number", here,
                           &out_.warnings);
        const std::string var = lookup(reader.params, "varname", std::string(), asString,
                                       "a string or token", here, &out_.warnings);
        if (var.empty()) {
            out_.warnings.push_back(here + ": no varname; its input is the fallback");
            return -1;
        }
        auto& names = out_.primvars;
        auto it = std::find(names.begin(), names.end(), var);
        if (it != names.end()) return int(it - names.begin());
        names.push_back(var);
        return int(names.size()) - 1;
    }

    NormalInput normal(const std::string& name) {
        NormalInput in;
        const Connection* conn = nullptr;
        const ShaderNode* up = upstream(name, &conn);
        if (!up) {
            if (surface_->params.count(name) && name != "normal")
                warn("input '" + name +
                     "' has a value but no texture; a normal input needs a UsdUVTexture");
            return in;
        }
        if (up->id != "UsdUVTexture") {
            unsupportedUpstream(name, *up);
            return in;
        }
        in.texture = texture(conn->node, *up, name);
        if (in.texture >= 0) {
            const TextureRef& t = out_.textures[size_t(in.texture)];
            // UsdPreviewSurface wants [-1, 1]; an integer image (which holds
            // only [0, 1]) read as it is tilts every normal towards +x+y+z.
            if (t.scale == Vec4(1) && t.bias == Vec4(0) && isIntegerImage(t.path))
                warn("normal map '" + conn->node +
                     "' has no scale (2,2,2,1) / bias (-1,-1,-1,0): texel values are used as they "
                     "are");
        }
        return in;
    }

    Vec4 textureFallback(const ShaderNode& n) {
        return lookup(n.params, "fallback", Vec4(0, 0, 0, 1), asVec4, "a float4",
                      "material '" + net_.name + "', shader '" + n.id + "'", &out_.warnings);
    }

    // Texture index of a UsdUVTexture node (one TextureRef per node, shared by
    // every input that reads it); -1 when its file cannot be used.
    int texture(const std::string& path, const ShaderNode& n, const std::string& forInput) {
        auto cached = textureOfNode_.find(path);
        if (cached != textureOfNode_.end()) return cached->second;
        const std::string here = "material '" + net_.name + "', texture '" + path + "'";
        auto& warnings = out_.warnings;
        int index = -1;
        std::string file;
        auto f = n.params.find("file");
        if (f != n.params.end()) {
            if (auto a = std::get_if<AssetPath>(&f->second)) {
                file = a->resolved;
                if (file.empty() && !a->authored.empty())
                    warnings.push_back(here + ": file '" + a->authored + "' not found; input '" +
                                       forInput + "' uses the fallback");
            } else if (!asString(f->second, &file)) {
                warnings.push_back(here + ": 'file' is " + typeName(f->second) +
                                   ", not an asset; input '" + forInput + "' uses the fallback");
            }
        } else {
            warnings.push_back(here + ": no file; input '" + forInput + "' uses the fallback");
        }
        if (!file.empty()) {
            TextureRef ref;
            ref.path = file;
            ref.flipV = true; // USD's st origin is the image's bottom-left
            ref.wrapS = wrap(n, "wrapS", here);
            ref.wrapT = wrap(n, "wrapT", here);
            ref.scale = lookup(n.params, "scale", Vec4(1), asVec4, "a float4", here, &warnings);
            ref.bias = lookup(n.params, "bias", Vec4(0), asVec4, "a float4", here, &warnings);
            ref.fallback = textureFallback(n);
            ref.colorSpace = colorSpace(n, here);
            readCoordinates(n, here, &ref);
            index = int(out_.textures.size());
            out_.textures.push_back(ref);
        }
        textureOfNode_[path] = index;
        return index;
    }

    TextureWrap wrap(const ShaderNode& n, const char* name, const std::string& here) {
        const std::string w = lookup(n.params, name, std::string("useMetadata"), asString,
                                     "a token", here, &out_.warnings);
        if (w == "repeat") return TextureWrap::Repeat;
        if (w == "clamp") return TextureWrap::Clamp;
        if (w == "mirror") return TextureWrap::Mirror;
        // useMetadata: the engine reads no wrap metadata; Storm then clamps to
        // a black border, so "black" keeps the two delegates alike.
        if (w != "black" && w != "useMetadata")
            out_.warnings.push_back(here + ": unknown " + name + " '" + w + "'; using black");
        return TextureWrap::Black;
    }

    std::string colorSpace(const ShaderNode& n, const std::string& here) {
        const std::string cs = lookup(n.params, "sourceColorSpace", std::string("auto"), asString,
                                      "a token", here, &out_.warnings);
        if (cs == "raw") return "raw";
        if (cs == "sRGB") return "sRGB";
        if (cs != "auto")
            out_.warnings.push_back(here + ": unknown sourceColorSpace '" + cs + "'; using auto");
        // "auto" defers to the colorSpace metadata of the file attribute, then to the file.
        std::string meta;
        auto it = n.params.find("colorSpace:file");
        if (it != n.params.end() && asString(it->second, &meta) && !meta.empty()) return meta;
        return "auto";
    }

    // Follows the texture's st input through an optional UsdTransform2d to a
    // primvar reader: the uv transform goes into the TextureRef, the primvar
    // name becomes the material's uv set.
    void readCoordinates(const ShaderNode& tex, const std::string& here, TextureRef* ref) {
        const ShaderNode* node = &tex;
        for (int hops = 0; hops < 4; ++hops) {
            auto c = node->connections.find(node == &tex ? "st" : "in");
            if (c == node->connections.end()) break;
            auto up = net_.nodes.find(c->second.node);
            if (up == net_.nodes.end()) break;
            node = &up->second;
            if (node->id == "UsdTransform2d") {
                const std::string w = "material '" + net_.name + "', transform '" + up->first + "'";
                ref->uvScale =
                    lookup(node->params, "scale", Vec2(1), asVec2, "a float2", w, &out_.warnings);
                ref->uvOffset = lookup(node->params, "translation", Vec2(0), asVec2, "a float2", w,
                                       &out_.warnings);
                ref->uvRotation =
                    lookup(node->params, "rotation", 0.0f, asFloat, "a float", w, &out_.warnings) *
                    kPi / 180.0f;
                continue;
            }
            if (node->id.rfind("UsdPrimvarReader_", 0) == 0) {
                std::string var = lookup(node->params, "varname", std::string(), asString,
                                         "a string or token", here, &out_.warnings);
                if (var.empty()) var = "st";
                if (!uvChosen_) {
                    out_.uvPrimvar = var;
                    uvChosen_ = true;
                } else if (var != out_.uvPrimvar) {
                    out_.warnings.push_back(here + ": reads primvar '" + var +
                                            "' but the material already reads '" + out_.uvPrimvar +
                                            "'; Dermis uses one uv set per material");
                }
                return;
            }
            break;
        }
        if (!uvChosen_) {
            out_.warnings.push_back(
                here + ": st is not connected to a primvar reader; reading primvar 'st'");
            uvChosen_ = true;
        }
    }

    // UsdPreviewSurface's displacement: a texture's channel, in the mesh's units along the
    // normal (the texture's scale and bias give its range). A constant would move the whole
    // surface: not supported.
    void translateDisplacement() {
        if (!authored("displacement")) return;
        const FloatInput d = scalar("displacement", 0);
        if (d.texture < 0) {
            if (d.value != 0)
                warn("input 'displacement' is a constant, not a texture; not displaced");
            return;
        }
        m().displacement.texture = d.texture;
        m().displacement.channel = d.channel;
    }
    MaterialDesc& m() { return out_.material; }

    // The skin extension inputs (DermisSkinAPI) on the same UsdPreviewSurface.
    void translateSkin() {
        MaterialDesc& m = out_.material;
        bool any = false;
        std::set<std::string> names;
        for (const auto& [k, v] : surface_->params)
            names.insert(k);
        for (const auto& [k, v] : surface_->connections)
            names.insert(k);
        static const std::set<std::string> known = {skin::kDiffuseNormal[0],
                                                    skin::kDiffuseNormal[1],
                                                    skin::kDiffuseNormal[2],
                                                    skin::kSpecularNormal,
                                                    skin::kSpecularIntensity,
                                                    skin::kRoughness,
                                                    skin::kSkin,
                                                    skin::kIor,
                                                    skin::kUnitsPerMm,
                                                    skin::kShadingMode};
        for (const std::string& k : names) {
            if (k.rfind(skin::kPrefix, 0) != 0) continue;
            any = true;
            if (!known.count(k)) warn("unknown skin input '" + k + "'; ignored");
        }
        const bool isSkin = flag(skin::kSkin, any);
        if (!isSkin) return;
        m.type = MaterialType::Skin;
        m.roughness = scalar(skin::kRoughness, skin_defaults::kRoughness);
        m.ior = scalar(skin::kIor, skin_defaults::kIor);
        m.specularIntensity = scalar(skin::kSpecularIntensity, skin_defaults::kSpecularIntensity);
        for (int k = 0; k < 3; ++k)
            m.diffuseNormal[k] = normal(skin::kDiffuseNormal[k]);
        m.specularNormal = normal(skin::kSpecularNormal);
        // Unauthored, the stage's units apply (applied when the scene is built).
        const float upm = constant(skin::kUnitsPerMm, kUsdDefaultUnitsPerMm);
        out_.unitsPerMmAuthored = authored(skin::kUnitsPerMm) && upm > 0;
        if (upm > 0) {
            m.scattering.unitsPerMm = upm;
        } else {
            warn(std::string("'") + skin::kUnitsPerMm +
                 "' must be positive; using the stage's units");
            m.scattering.unitsPerMm = kUsdDefaultUnitsPerMm;
        }
        const std::string mode = token(skin::kShadingMode, "");
        if (!mode.empty() && !parseShadingMode(mode, &m.shadingMode))
            warn(std::string("'") + skin::kShadingMode + "' is '" + mode + "', not " +
                 shadingModeNameList() + "; using wavelength");
        for (const char* preview :
             {"roughness", "ior", "useSpecularWorkflow", "specularColor", "metallic", "clearcoat"})
            if (authored(preview))
                warn(std::string("skin material: UsdPreviewSurface input '") + preview +
                     "' is not used (the skin inputs replace it)");
    }

    const NetworkDesc& net_;
    MaterialResult& out_;
    const ShaderNode* surface_ = nullptr;
    std::string surfacePath_;
    std::map<std::string, int> textureOfNode_;
    bool uvChosen_ = false;
};

// ---------------------------------------------------------------------------
// Meshes

// Where each output corner's data comes from, and which face it belongs to.
struct CornerMap {
    std::vector<int> source; // output corner -> input corner (winding flip)
    std::vector<int> face;   // output corner -> face (-1: past a bad face count)
};

CornerMap mapCorners(const MeshInput& in, std::vector<std::string>* warnings) {
    CornerMap map;
    const size_t total = in.faceVertexIndices.size();
    map.source.resize(total);
    std::iota(map.source.begin(), map.source.end(), 0);
    map.face.assign(total, -1);
    size_t offset = 0;
    bool truncated = false;
    for (size_t f = 0; f < in.faceVertexCounts.size(); ++f) {
        const int n = in.faceVertexCounts[f];
        if (n < 0 || offset + size_t(n) > total) {
            warnings->push_back("mesh '" + in.name +
                                "': faceVertexCounts exceed faceVertexIndices at face " +
                                std::to_string(f) + "; the remaining faces are dropped");
            truncated = true;
            break;
        }
        for (int k = 0; k < n; ++k) {
            // Left-handed faces keep their first corner and reverse the rest.
            map.source[offset + k] = int(offset) + (in.leftHanded && k > 0 ? n - k : k);
            map.face[offset + k] = int(f);
        }
        offset += size_t(n);
    }
    if (!truncated && offset < total)
        warnings->push_back("mesh '" + in.name + "': " + std::to_string(total - offset) +
                            " face vertex indices are not used by any face");
    return map;
}

template <int N> using VecN = glm::vec<N, float, glm::defaultp>;

// Converts a primvar into MeshDesc's layout: per vertex (size == points) or
// per corner (size == faceVertexIndices, *faceVarying set). Returns "" or why
// it cannot be used.
template <int N>
std::string layoutPrimvar(const PrimvarInput& pv, const MeshInput& in, const CornerMap& corners,
                          std::vector<VecN<N>>* out, bool* faceVarying) {
    if (pv.components != N)
        return "has " +
               (pv.typeName.empty() ? std::to_string(pv.components) + " components"
                                    : "type " + pv.typeName) +
               ", expected " + std::to_string(N) + " components";
    const size_t count = pv.values.size() / N;
    auto element = [&](size_t i) {
        VecN<N> v;
        for (int c = 0; c < N; ++c)
            v[c] = pv.values[i * N + c];
        return v;
    };
    const size_t nCorners = in.faceVertexIndices.size();
    auto perCorner = [&](auto sourceOf) {
        out->resize(nCorners);
        for (size_t c = 0; c < nCorners; ++c)
            (*out)[c] = element(sourceOf(c));
        *faceVarying = true;
    };
    auto sizeError = [&](const char* what, size_t expected) {
        return std::string(what) + " primvar has " + std::to_string(count) + " values, expected " +
               std::to_string(expected);
    };
    switch (pv.interpolation) {
    case Interpolation::Constant:
        if (count < 1) return sizeError("constant", 1);
        perCorner([](size_t) { return size_t(0); });
        return {};
    case Interpolation::Uniform:
        if (count != in.faceVertexCounts.size())
            return sizeError("uniform", in.faceVertexCounts.size());
        for (int f : corners.face)
            if (f < 0) return "uniform primvar on a mesh with bad face counts";
        perCorner([&](size_t c) { return size_t(corners.face[c]); });
        return {};
    case Interpolation::Vertex:
    case Interpolation::Varying:
        if (count != in.points.size()) return sizeError("vertex", in.points.size());
        out->resize(count);
        for (size_t i = 0; i < count; ++i)
            (*out)[i] = element(i);
        *faceVarying = false;
        return {};
    case Interpolation::FaceVarying:
        if (count != nCorners) return sizeError("faceVarying", nCorners);
        perCorner([&](size_t c) { return size_t(corners.source[c]); });
        return {};
    case Interpolation::Instance:
        return "instance-rate primvar on a mesh";
    }
    return "unknown interpolation";
}

// Mean of a colour/opacity primvar, for the fallback material.
template <int N> VecN<N> meanOf(const PrimvarInput& pv) {
    VecN<N> sum(0);
    size_t n = 0;
    for (size_t i = 0; i + N <= pv.values.size(); i += N) {
        VecN<N> v;
        bool finite = true;
        for (int c = 0; c < N; ++c) {
            v[c] = pv.values[i + c];
            finite = finite && std::isfinite(v[c]);
        }
        if (!finite) continue;
        sum += v;
        ++n;
    }
    return n ? sum / float(n) : VecN<N>(-1);
}

SubdivScheme parseScheme(const std::string& s, const std::string& mesh,
                         std::vector<std::string>* w) {
    if (s == "catmullClark") return SubdivScheme::CatmullClark;
    if (s == "loop") return SubdivScheme::Loop;
    if (s == "bilinear") return SubdivScheme::Bilinear;
    if (s != "none" && !s.empty())
        w->push_back("mesh '" + mesh + "': unknown subdivision scheme '" + s + "'; not subdivided");
    return SubdivScheme::None;
}

} // namespace

MaterialResult translateMaterialNetwork(const NetworkDesc& network) {
    MaterialResult out;
    NetworkTranslator(network, &out).run();
    return out;
}

int PrimvarSlots::slot(const std::string& name) {
    return slots_.emplace(name, kVertexColorSlot + 1 + int(slots_.size())).first->second;
}

int appendMaterial(SceneDesc& scene, MaterialDesc m, const std::vector<TextureRef>& textures,
                   const std::vector<std::string>& primvars, PrimvarSlots& slots) {
    const int base = int(scene.textures.size());
    scene.textures.insert(scene.textures.end(), textures.begin(), textures.end());
    for (int* pv :
         {&m.diffuseColor.primvar, &m.emissiveColor.primvar, &m.specularColor.primvar,
          &m.roughness.primvar, &m.ior.primvar, &m.opacity.primvar, &m.metallic.primvar,
          &m.clearcoat.primvar, &m.clearcoatRoughness.primvar, &m.specularIntensity.primvar})
        *pv = *pv >= 0 && size_t(*pv) < primvars.size() ? slots.slot(primvars[size_t(*pv)]) : -1;
    for (int* t :
         {&m.diffuseColor.texture, &m.emissiveColor.texture, &m.roughness.texture, &m.ior.texture,
          &m.opacity.texture, &m.normal.texture, &m.specularColor.texture, &m.metallic.texture,
          &m.clearcoat.texture, &m.clearcoatRoughness.texture, &m.specularIntensity.texture,
          &m.diffuseNormal[0].texture, &m.diffuseNormal[1].texture, &m.diffuseNormal[2].texture,
          &m.specularNormal.texture})
        if (*t >= 0) *t += base;
    scene.materials.push_back(m);
    return int(scene.materials.size()) - 1;
}

MaterialResult fallbackMaterial(const MeshResult& mesh) {
    MaterialResult r;
    MaterialDesc& m = r.material;
    m.tintByVertexColor = false;
    m.diffuseColor.value =
        isFinite(mesh.displayColor) ? glm::clamp(mesh.displayColor, RGB(0), RGB(1)) : RGB(0.18f);
    m.opacity.value = std::isfinite(mesh.displayOpacity) ? clamp01(mesh.displayOpacity) : 1.0f;
    // Varying ones as if read by primvar readers whose fallbacks are their means.
    if (mesh.displayColorVaries) {
        m.diffuseColor.primvar = int(r.primvars.size());
        r.primvars.push_back("displayColor");
    }
    if (mesh.displayOpacityVaries) {
        m.opacity.primvar = int(r.primvars.size());
        r.primvars.push_back("displayOpacity");
    }
    r.valid = true;
    return r;
}

std::vector<MeshPrimvar> meshPrimvars(const MeshResult& mesh, const std::set<std::string>& names,
                                      PrimvarSlots& slots, std::vector<std::string>* missing) {
    std::vector<MeshPrimvar> out;
    for (const std::string& name : names) {
        auto it = mesh.primvarSets.find(name);
        if (it == mesh.primvarSets.end()) {
            missing->push_back(name);
            continue;
        }
        out.push_back({slots.slot(name), it->second.values, it->second.faceVarying});
    }
    return out;
}

namespace {

// MeshResult's subset fields from the mesh's GeomSubsets, with a warning naming the subset for
// each face index out of range and each face claimed twice.
void assignSubsets(const MeshInput& in, MeshResult* r) {
    const size_t faces = in.faceVertexCounts.size();
    std::vector<int> assigned(faces, -1);
    for (const FaceSubsetInput& subset : in.subsets) {
        if (subset.material.empty()) continue; // no binding: the mesh's material
        auto found =
            std::find(r->subsetMaterials.begin(), r->subsetMaterials.end(), subset.material);
        const int index = int(found - r->subsetMaterials.begin());
        size_t outside = 0, twice = 0, used = 0;
        for (int f : subset.faces) {
            if (f < 0 || size_t(f) >= faces)
                ++outside;
            else if (assigned[size_t(f)] >= 0)
                twice += assigned[size_t(f)] != index;
            else {
                assigned[size_t(f)] = index;
                ++used;
            }
        }
        const std::string here = "mesh '" + in.name + "': GeomSubset '" + subset.name + "': ";
        if (outside)
            r->warnings.push_back(here + std::to_string(outside) + " face index(es) outside 0.." +
                                  std::to_string(faces == 0 ? 0 : faces - 1) + "; ignored");
        if (twice)
            r->warnings.push_back(
                here + std::to_string(twice) +
                " face(s) are in an earlier subset too, whose material they keep");
        if (used && found == r->subsetMaterials.end())
            r->subsetMaterials.push_back(subset.material);
    }
    if (!r->subsetMaterials.empty()) r->faceSubsetMaterial = std::move(assigned);
}

constexpr int kMaxImplicitSegments = 1024;

} // namespace

PixelWindow productPixels(float ndcMinX, float ndcMinY, float ndcMaxX, float ndcMaxY, int width,
                          int height) {
    width = std::max(width, 0);
    height = std::max(height, 0);
    // A coordinate that is not a number gives the bound that holds no pixel.
    auto px = [](float v, int size, int fallback) {
        return std::isfinite(v) ? int(std::lround(std::clamp(v, 0.0f, 1.0f) * float(size)))
                                : fallback;
    };
    return {px(ndcMinX, width, width), px(1 - ndcMaxY, height, height), px(ndcMaxX, width, 0),
            px(1 - ndcMinY, height, 0)};
}

float productPixelAspect(float pixelAspect) {
    return std::isfinite(pixelAspect) && pixelAspect >= 1e-3f && pixelAspect <= 1e3f ? pixelAspect
                                                                                     : 1.0f;
}

int implicitSegments(const ImplicitSurfaceInput& shape, const std::vector<Mat4>& transforms,
                     const ImplicitView& view) {
    using Kind = ImplicitSurfaceInput::Kind;
    const int finest = revolvedShapeSegments(kImplicitChordError, kMaxImplicitSegments);
    if (view.width <= 0 || view.height <= 0) return finest;
    // The schema's fallbacks (implicitSurfaceMesh); what they cannot bound gets the finest.
    const bool capsule = shape.kind == Kind::Capsule;
    const double r = shape.radius.value_or(capsule ? 0.5 : 1.0);
    const double rb = shape.radiusBottom.value_or(r), h = shape.height.value_or(capsule ? 1 : 2);
    const double rt = shape.kind == Kind::Cone ? 0.0 : shape.radiusTop.value_or(r);
    double bound = 0; // the bounding sphere's radius about the origin
    switch (shape.kind) {
    case Kind::None:
        return finest;
    case Kind::Sphere:
        bound = r;
        break;
    case Kind::Cylinder:
    case Kind::Cone:
        bound = std::hypot(std::max(rb, rt), h / 2);
        break;
    case Kind::Capsule: // caps of radius up to max(rb, rt) sqrt(1 + slope^2) past the ends
        bound = h / 2 + std::max(rb, rt) * std::hypot(1.0, h > 0 ? (rb - rt) / h : 0.0);
        break;
    }
    if (!std::isfinite(bound) || !(bound > 0) || std::min({r, rb, rt, h}) < 0) return finest;
    const Camera camera(view.camera, view.width, view.height);
    const Vec3 eye = camera.position();
    double needed = 0; // the largest chord error allowed, as a fraction of the bound
    bool any = false;
    for (const Mat4& xf : transforms) {
        if (!isFinite(xf)) return finest;
        const double scale = std::max(
            {glm::length(Vec3(xf[0])), glm::length(Vec3(xf[1])), glm::length(Vec3(xf[2]))});
        const double radius = bound * scale;
        const double nearest = double(glm::length(Vec3(xf[3]) - eye)) - radius;
        if (!std::isfinite(radius) || !(radius > 0) || !(nearest > 0)) return finest;
        const double allowed = kImplicitPixelError * camera.pixelSizeAt(float(nearest)) / radius;
        if (!std::isfinite(allowed)) return finest;
        needed = any ? std::min(needed, allowed) : allowed;
        any = true;
    }
    if (!any) return finest;
    const int segments = revolvedShapeSegments(float(std::min(needed, 1.0)), kMaxImplicitSegments);
    int pow2 = 16;
    while (pow2 < segments && pow2 < finest)
        pow2 *= 2;
    return std::min(pow2, finest);
}

namespace {

// An implicit surface as a mesh input: the engine's tessellation of the shape, with its normals
// and a "st" of its own, and the authored primvars that still apply (constant ones).
MeshInput implicitSurfaceMesh(const MeshInput& in, std::vector<std::string>* warnings) {
    using Kind = ImplicitSurfaceInput::Kind;
    const ImplicitSurfaceInput& shape = in.implicitSurface;
    auto warn = [&](const std::string& msg) {
        warnings->push_back("implicit surface '" + in.name + "': " + msg);
    };
    // UsdGeom's fallbacks: a unit sphere; cylinders and cones of radius 1 and height 2;
    // capsules of radius 0.5 and height 1.
    const bool capsule = shape.kind == Kind::Capsule;
    auto length = [&](const std::optional<double>& v, const char* name, double fallback) {
        if (!v) return fallback;
        // Past this a float position or its square overflows.
        if (!std::isfinite(*v) || *v < 0 || *v > 1e18) {
            warn(std::string(name) + " " + std::to_string(*v) +
                 " is not a finite length >= 0; using " + std::to_string(fallback));
            return fallback;
        }
        return *v;
    };
    const double radius = length(shape.radius, "radius", capsule ? 0.5 : 1.0);
    RevolvedShape revolved;
    revolved.kind = shape.kind == Kind::Sphere    ? RevolvedShape::Kind::Sphere
                    : shape.kind == Kind::Capsule ? RevolvedShape::Kind::Capsule
                                                  : RevolvedShape::Kind::Cylinder;
    revolved.radiusBottom = float(length(shape.radiusBottom, "radiusBottom", radius));
    revolved.radiusTop =
        shape.kind == Kind::Cone ? 0.0f : float(length(shape.radiusTop, "radiusTop", radius));
    revolved.height = float(length(shape.height, "height", capsule ? 1.0 : 2.0));
    MeshInput out;
    out.name = in.name;
    if (std::max(revolved.radiusBottom, revolved.radiusTop) <= 0) {
        warn("its radius is 0; not rendered");
        return out;
    }
    const MeshDesc mesh =
        shape.segments > 0
            ? makeRevolvedShape(revolved, std::min(shape.segments, kMaxImplicitSegments))
            : makeRevolvedShape(revolved, shape.chordError, kMaxImplicitSegments);

    // The shape's +z becomes the axis, as UsdImaging's implicit basis turns it.
    int spine = 2;
    if (shape.axis == "X" || shape.axis == "x")
        spine = 0;
    else if (shape.axis == "Y" || shape.axis == "y")
        spine = 1;
    else if (!shape.axis.empty() && shape.axis != "Z" && shape.axis != "z")
        warn("axis '" + shape.axis + "' is not X, Y or Z; using Z");
    auto turn = [spine](const Vec3& v) {
        Vec3 out;
        out[spine] = v.z;
        out[(spine + 1) % 3] = v.x;
        out[(spine + 2) % 3] = v.y;
        return out;
    };

    for (const Vec3& p : mesh.positions)
        out.points.push_back(turn(p));
    out.faceVertexCounts = mesh.faceVertexCounts;
    out.faceVertexIndices = mesh.faceVertexIndices;
    std::vector<std::string> dropped;
    for (const auto& [name, pv] : in.primvars)
        if (pv.interpolation == Interpolation::Constant)
            out.primvars[name] = pv;
        else if (name != "points" && name != "normals")
            dropped.push_back("'" + name + "'");
    if (!dropped.empty()) {
        std::string names;
        for (const std::string& n : dropped)
            names += (names.empty() ? "" : ", ") + n;
        warn("primvar(s) " + names +
             " vary over the host's coarse tessellation, which is not rendered; ignored");
    }
    PrimvarInput normals{Interpolation::Vertex, 3, {}, "normal3f[]"};
    for (const Vec3& n : mesh.normals) {
        const Vec3 t = turn(n);
        normals.values.insert(normals.values.end(), {t.x, t.y, t.z});
    }
    out.primvars["normals"] = std::move(normals);
    if (!out.primvars.count("st")) {
        PrimvarInput st{Interpolation::Vertex, 2, {}, "texCoord2f[]"};
        for (const Vec2& uv : mesh.uvs)
            st.values.insert(st.values.end(), {uv.x, uv.y});
        out.primvars["st"] = std::move(st);
    }
    return out;
}

} // namespace

std::vector<int> faceMaterials(const MeshResult& mesh,
                               const std::function<int(const std::string&)>& sceneMaterial) {
    std::vector<int> scene;
    for (const std::string& path : mesh.subsetMaterials)
        scene.push_back(sceneMaterial(path));
    if (std::all_of(scene.begin(), scene.end(), [](int m) { return m < 0; })) return {};
    std::vector<int> out(mesh.faceSubsetMaterial.size(), -1);
    for (size_t f = 0; f < out.size(); ++f) {
        const int s = mesh.faceSubsetMaterial[f];
        if (s >= 0 && size_t(s) < scene.size()) out[f] = scene[size_t(s)];
    }
    return out;
}

namespace {

template <int N>
std::string layoutPrimvarSet(const PrimvarInput& pv, const MeshInput& in, const CornerMap& corners,
                             PrimvarSet* set) {
    std::vector<VecN<N>> values;
    if (pv.interpolation == Interpolation::Constant && pv.values.size() >= N) {
        values.resize(1);
        for (int c = 0; c < N; ++c)
            values[0][c] = pv.values[size_t(c)];
    } else if (std::string why = layoutPrimvar<N>(pv, in, corners, &values, &set->faceVarying);
               !why.empty()) {
        return why;
    }
    set->values.resize(values.size());
    for (size_t i = 0; i < values.size(); ++i) {
        Vec4 v(N == 1 ? values[i][0] : 0.0f); // a scalar fills the four components
        for (int c = 0; c < N; ++c)
            v[c] = values[i][c];
        set->values[i] = v;
    }
    return {};
}

// A numeric primvar as a PrimvarSet (MeshResult::primvarSets); one whose layout does not fit the
// mesh is left out (a material reading it then gets its reader's fallback). Returns "" or why it
// does not fit.
std::string addPrimvarSet(const std::string& name, const PrimvarInput& pv, const MeshInput& in,
                          const CornerMap& corners, MeshResult* r) {
    PrimvarSet set;
    std::string why;
    switch (pv.components) {
    case 1:
        why = layoutPrimvarSet<1>(pv, in, corners, &set);
        break;
    case 2:
        why = layoutPrimvarSet<2>(pv, in, corners, &set);
        break;
    case 3:
        why = layoutPrimvarSet<3>(pv, in, corners, &set);
        break;
    case 4:
        why = layoutPrimvarSet<4>(pv, in, corners, &set);
        break;
    default:
        return "has " + std::to_string(pv.components) + " components";
    }
    if (!why.empty()) return why;
    size_t bad = 0;
    for (Vec4& v : set.values)
        if (!isFinite(v)) {
            v = Vec4(0);
            ++bad;
        }
    if (bad)
        r->warnings.push_back("mesh '" + in.name + "': primvar '" + name + "' has " +
                              std::to_string(bad) + " NaN/Inf value(s); read as 0");
    r->primvarSets[name] = std::move(set);
    return {};
}

} // namespace

MeshResult translateMesh(const MeshInput& in) {
    if (in.implicitSurface.kind != ImplicitSurfaceInput::Kind::None) {
        std::vector<std::string> warnings;
        MeshResult r = translateMesh(implicitSurfaceMesh(in, &warnings));
        r.warnings.insert(r.warnings.begin(), warnings.begin(), warnings.end());
        return r;
    }
    MeshResult r;
    MeshDesc& m = r.mesh;
    m.name = in.name;
    auto warn = [&](const std::string& msg) {
        r.warnings.push_back("mesh '" + in.name + "': " + msg);
    };
    if (in.points.empty() || in.faceVertexCounts.empty() || in.faceVertexIndices.empty()) {
        warn("no points or no faces; not rendered");
        return r;
    }
    size_t bad = 0;
    for (const Vec3& p : in.points)
        bad += isFinite(p) ? 0 : 1;
    if (bad == in.points.size()) {
        warn("every point is NaN or infinite; not rendered");
        return r;
    }
    if (bad)
        warn(std::to_string(bad) +
             " point(s) are NaN or infinite; the faces using them are dropped");

    const CornerMap corners = mapCorners(in, &r.warnings);
    m.positions = in.points;
    m.faceVertexCounts = in.faceVertexCounts;
    m.faceVertexIndices.resize(in.faceVertexIndices.size());
    for (size_t c = 0; c < corners.source.size(); ++c)
        m.faceVertexIndices[c] = in.faceVertexIndices[size_t(corners.source[c])];
    m.holeFaces = in.holeIndices;
    m.holeFaces.insert(m.holeFaces.end(), in.invisibleFaces.begin(), in.invisibleFaces.end());
    assignSubsets(in, &r);

    m.scheme = parseScheme(in.scheme, in.name, &r.warnings);
    m.refineLevel = std::clamp(in.refineLevel, 0, 8);
    if (m.refineLevel != in.refineLevel)
        warn("refine level " + std::to_string(in.refineLevel) + " clamped to 0..8");
    if (m.scheme == SubdivScheme::None) m.refineLevel = 0;
    const std::string& vr = in.vertexInterpolationRule;
    if (vr == "none")
        m.boundary = BoundaryInterpolation::None;
    else if (vr == "edgeOnly")
        m.boundary = BoundaryInterpolation::EdgeOnly;
    else if (vr == "edgeAndCorner" || vr.empty())
        m.boundary = BoundaryInterpolation::EdgeAndCorner;
    else
        warn("unknown interpolateBoundary '" + vr + "'; using edgeAndCorner");
    static const std::map<std::string, FVarInterpolation> fvar = {
        {"none", FVarInterpolation::None},
        {"cornersOnly", FVarInterpolation::CornersOnly},
        {"cornersPlus1", FVarInterpolation::CornersPlus1},
        {"cornersPlus2", FVarInterpolation::CornersPlus2},
        {"boundaries", FVarInterpolation::Boundaries},
        {"all", FVarInterpolation::All}};
    if (!in.faceVaryingInterpolationRule.empty()) {
        auto it = fvar.find(in.faceVaryingInterpolationRule);
        if (it != fvar.end())
            m.fvarInterpolation = it->second;
        else
            warn("unknown faceVaryingLinearInterpolation '" + in.faceVaryingInterpolationRule +
                 "'; using cornersPlus1");
    }

    // Creases arrive as vertex chains; the engine wants one edge per pair.
    size_t edgesTotal = 0;
    for (int len : in.creaseLengths)
        edgesTotal += len > 1 ? size_t(len) - 1 : 0; // len - 1 overflows at INT_MIN
    const bool perEdge = in.creaseSharpnesses.size() == edgesTotal &&
                         in.creaseSharpnesses.size() != in.creaseLengths.size();
    size_t pos = 0, edge = 0;
    for (size_t k = 0; k < in.creaseLengths.size(); ++k) {
        const int len = in.creaseLengths[k];
        if (len < 0 || pos + size_t(len) > in.creaseIndices.size()) {
            warn("crease lengths exceed crease indices; remaining creases ignored");
            break;
        }
        for (int e = 0; e + 1 < len; ++e, ++edge) {
            const size_t si = perEdge ? edge : k;
            float s = si < in.creaseSharpnesses.size() ? in.creaseSharpnesses[si] : 10.0f;
            if (!std::isfinite(s)) s = 10.0f;
            m.creaseIndices.push_back(in.creaseIndices[pos + size_t(e)]);
            m.creaseIndices.push_back(in.creaseIndices[pos + size_t(e) + 1]);
            m.creaseSharpness.push_back(s);
        }
        pos += size_t(len);
    }
    m.cornerIndices = in.cornerIndices;
    m.cornerSharpness = in.cornerSharpnesses;
    if (m.cornerSharpness.size() != m.cornerIndices.size() && !m.cornerIndices.empty())
        warn("corner sharpnesses do not match corner indices; missing ones are 10");

    for (const auto& [name, pv] : in.primvars) {
        std::string why;
        if (name == "points") continue;
        const std::string setWhy =
            name != "normals" ? addPrimvarSet(name, pv, in, corners, &r) : std::string();
        if (name == "normals") {
            // UsdGeomMesh: subdivision defines its own normals; authored ones are ignored.
            if (m.scheme != SubdivScheme::None) continue;
            why = layoutPrimvar<3>(pv, in, corners, &m.normals, &m.normalsFaceVarying);
        } else if (name == "displayColor" || name == "displayOpacity") {
            // The fallback material's: the mean, and where it varies and fits, the set laid out
            // above read per point.
            const bool color = name == "displayColor";
            if (pv.components != (color ? 3 : 1)) {
                why = color ? "is not a color3f" : "is not a float";
                r.primvarSets.erase(name);
            } else {
                const Vec3 mean = color ? meanOf<3>(pv) : Vec3(meanOf<1>(pv).x);
                const bool varies = pv.interpolation != Interpolation::Constant;
                if (varies && !setWhy.empty())
                    warn("primvar '" + name + "' " + setWhy + "; its mean is used");
                if (mean.x >= 0) {
                    if (color)
                        r.displayColor = mean;
                    else
                        r.displayOpacity = mean.x;
                }
                (color ? r.displayColorVaries : r.displayOpacityVaries) = varies && setWhy.empty();
            }
        } else if (pv.components == 2 && pv.interpolation != Interpolation::Constant) {
            UvSet uv;
            why = layoutPrimvar<2>(pv, in, corners, &uv.uvs, &uv.faceVarying);
            if (why.empty())
                r.uvSets[name] = std::move(uv);
            else if (name != "st")
                why.clear(); // other float2 primvars need not be uvs
        } else if (name == "st") {
            why = "is not a float2 array";
        }
        if (!why.empty()) {
            warn("primvar '" + name + "' " + why + "; ignored");
            if (name == "normals") m.normals.clear();
        }
    }
    r.renderable = true;
    return r;
}

const UvSet* chooseUvSet(const MeshResult& mesh, const std::string& primvar) {
    for (const std::string& name : {primvar, std::string("st")}) {
        auto it = mesh.uvSets.find(name);
        if (it != mesh.uvSets.end()) return &it->second;
    }
    return nullptr;
}

Mat4 toMat4(const Matrix4d& m) {
    Mat4 r;
    for (int c = 0; c < 4; ++c)
        for (int k = 0; k < 4; ++k)
            r[c][k] = float(m[size_t(c * 4 + k)]);
    return r;
}

CameraDesc cameraFromHydra(const Matrix4d& worldToView, const Matrix4d& p, float fStop,
                           float focusDistance, float focalLength) {
    CameraDesc cam;
    glm::dmat4 view;
    for (int c = 0; c < 4; ++c)
        for (int k = 0; k < 4; ++k)
            view[c][k] = worldToView[size_t(c * 4 + k)];
    const glm::dmat4 toWorld = glm::inverse(view);
    cam.cameraToWorld = Mat4(toWorld);
    auto at = [&](int row, int col) { return p[size_t(row * 4 + col)]; };
    const double p00 = at(0, 0), p11 = at(1, 1);
    if (!(std::abs(p00) > 1e-12) || !(std::abs(p11) > 1e-12) || !std::isfinite(p00) ||
        !std::isfinite(p11))
        return cam; // the engine's default camera; its transform is still checked
    cam.useScreenWindow = true;
    cam.orthographic = at(2, 3) == 0.0 && at(3, 3) != 0.0;
    if (cam.orthographic) {
        // x_ndc = x * P00 + P30 on the camera plane.
        cam.screenMin = Vec2(float((-1 - at(3, 0)) / p00), float((-1 - at(3, 1)) / p11));
        cam.screenMax = Vec2(float((1 - at(3, 0)) / p00), float((1 - at(3, 1)) / p11));
        const double p22 = at(2, 2), p32 = at(3, 2);
        if (p22 != 0) {
            cam.nearClip = float((p32 + 1) / p22);
            cam.farClip = float((p32 - 1) / p22);
        }
    } else {
        // On the plane z = -1 (w = 1): x_ndc = x * P00 - P20. A 90 degree field
        // of view makes the engine's screen window exactly that plane.
        cam.verticalFovDegrees = 90;
        cam.screenMin = Vec2(float((-1 + at(2, 0)) / p00), float((-1 + at(2, 1)) / p11));
        cam.screenMax = Vec2(float((1 + at(2, 0)) / p00), float((1 + at(2, 1)) / p11));
        const double p22 = at(2, 2), p32 = at(3, 2);
        if (p22 - 1 != 0) cam.nearClip = float(p32 / (p22 - 1));
        cam.farClip = p22 + 1 != 0 ? float(p32 / (p22 + 1)) : kInfinity;
    }
    if (!std::isfinite(cam.nearClip) || cam.nearClip < 0) cam.nearClip = 0;
    if (!(cam.farClip > cam.nearClip)) cam.farClip = kInfinity;
    if (fStop > 0 && focusDistance > 0 && focalLength > 0 && !cam.orthographic) {
        cam.fStop = fStop;
        cam.focusDistance = focusDistance;
        cam.focalLength = focalLength;
    }
    return cam;
}

float hydraDepth(const Matrix4d& p, float eyeDepth) {
    if (!std::isfinite(eyeDepth)) return 1.0f;
    const double z = -double(eyeDepth);
    const double clipZ = z * p[10] + p[14];
    const double clipW = z * p[11] + p[15];
    if (clipW == 0) return 1.0f;
    const double ndc = clipZ / clipW;
    return std::isfinite(ndc) ? float(std::clamp(0.5 * ndc + 0.5, 0.0, 1.0)) : 1.0f;
}

LightLinkGroups::LightLinkGroups(const std::set<std::string>& ids,
                                 std::vector<std::string>* warnings) {
    size_t dropped = 0;
    for (const std::string& id : ids) {
        if (id.empty()) continue;
        if (int(groups_.size()) < kMaxLightGroups)
            groups_.emplace(id, int(groups_.size()));
        else
            ++dropped;
    }
    if (dropped)
        warnings->push_back("light linking: " + std::to_string(groups_.size() + dropped) +
                            " collections, more than the " + std::to_string(kMaxLightGroups) +
                            " the renderer links; the last " + std::to_string(dropped) +
                            " in name order link every prim");
}

int LightLinkGroups::group(const std::string& id) const {
    auto it = groups_.find(id);
    return it == groups_.end() ? -1 : it->second;
}

uint32_t LightLinkGroups::groupsOf(const std::vector<std::string>& categories) const {
    uint32_t bits = 0;
    for (const std::string& c : categories)
        if (const int g = group(c); g >= 0) bits |= 1u << g;
    return bits;
}

LightResult translateLight(const LightInput& in) {
    LightResult r;
    LightDesc& l = r.light;
    l.name = in.name;
    l.type = in.type;
    const std::string here = "light '" + in.name + "'";
    auto& w = r.warnings;
    auto f = [&](const char* name, float def) {
        return lookup(in.params, name, def, asFloat, "a float", here, &w);
    };
    auto b = [&](const char* name, bool def) {
        return lookup(in.params, name, def, asBool, "a bool", here, &w);
    };
    l.intensity = f("intensity", in.type == LightType::Distant ? 50000.0f : 1.0f);
    l.exposure = std::clamp(f("exposure", 0), -50.0f, 50.0f);
    l.color = lookup(in.params, "color", RGB(1), asColor, "a color3f", here, &w);
    l.enableColorTemperature = b("enableColorTemperature", false);
    l.colorTemperature = f("colorTemperature", 6500);
    l.normalize = b("normalize", false);
    l.radius = f("radius", 0.5f);
    l.width = f("width", 1);
    l.height = f("height", 1);
    l.length = f("length", 1);
    l.angleDegrees = f("angle", 0.53f);
    l.transform = toMat4(in.transform);
    auto tex = in.params.find("texture:file");
    if (tex != in.params.end()) {
        std::string path;
        if (auto a = std::get_if<AssetPath>(&tex->second)) {
            path = a->resolved;
            if (path.empty() && !a->authored.empty())
                w.push_back(here + ": texture '" + a->authored +
                            "' not found; using a constant colour");
        } else if (!std::holds_alternative<std::monostate>(tex->second) &&
                   !asString(tex->second, &path)) {
            w.push_back(here + ": texture:file is " + typeName(tex->second) +
                        ", not an asset; ignored");
        }
        l.texture.path = path;
        if (!path.empty() && in.type != LightType::Dome)
            w.push_back(here + ": textures on area lights are not supported; ignored");
    }
    if (in.type == LightType::Dome) {
        // UsdLux puts longitude 0 (the image centre) on +Z; the engine's
        // lat-long centre looks down -Z: turn the map half a turn about +Y.
        l.transform = l.transform * glm::rotate(Mat4(1), kPi, Vec3(0, 1, 0));
    }
    return r;
}

} // namespace dermis::hydra
