#include "gltf_loader.h"

#include "core/image.h"
#include "core/log.h"
#include "shading/texture.h"

#include <tiny_gltf.h>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>

#include <climits>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <unistd.h>

namespace dermis {

namespace fs = std::filesystem;
namespace tg = tinygltf;

namespace {

constexpr const char* kSkinExtension = "DERMIS_materials_skin";

struct ImageBytes {
    std::map<int, std::vector<unsigned char>> bytes; // image index -> encoded file bytes
    const tg::Model* model = nullptr;                // being loaded (its buffers come first)
};

// tinygltf hands us the encoded bytes; decoding is left to OpenImageIO later.
bool keepImageBytes(tg::Image* image, const int index, std::string* err, std::string*, int, int,
                    const unsigned char* data, int size, void* user) {
    auto* store = static_cast<ImageBytes*>(user);
    // tinygltf 2.7 passes an image's buffer view without checking that it lies inside its
    // buffer, so `data` may run past it (a heap over-read found by fuzz_gltf): check first.
    if (image && image->bufferView >= 0 && store->model) {
        const auto& views = store->model->bufferViews;
        const auto& buffers = store->model->buffers;
        bool inside = size_t(image->bufferView) < views.size();
        if (inside) {
            const tg::BufferView& bv = views[image->bufferView];
            inside = bv.buffer >= 0 && size_t(bv.buffer) < buffers.size() &&
                     bv.byteOffset <= buffers[bv.buffer].data.size() &&
                     bv.byteLength <= buffers[bv.buffer].data.size() - bv.byteOffset;
        }
        if (!inside) {
            if (err)
                *err += "image " + std::to_string(index) +
                        ": its buffer view lies outside its buffer\n";
            return false;
        }
    }
    if (data && size > 0) store->bytes[index].assign(data, data + size);
    return true;
}

// tinygltf's own reader sizes a file by tellg, which for a folder on ext4 is 2^63 - 1, and
// allocates that: a URI naming a folder ("", a bad %-escape, "textures/") threw from inside the
// parser (found by fuzz_gltf). Regular files only, within the image memory limit.
bool readWholeFile(std::vector<unsigned char>* out, std::string* err, const std::string& path,
                   void*) {
    auto refuse = [&](const std::string& why) {
        if (err) *err += "'" + path + "': " + why + "\n";
        return false;
    };
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) return refuse("not a file");
    const uintmax_t size = fs::file_size(path, ec);
    if (ec || size == 0) return refuse("empty or unreadable");
    if (size > imageMemoryLimit())
        return refuse(std::to_string(size >> 20) + " MB, over the limit of " +
                      std::to_string(imageMemoryLimit() >> 20) +
                      " MB (DERMIS_MAX_IMAGE_MB raises it)");
    std::ifstream f(path, std::ios::binary);
    out->resize(size_t(size));
    if (!f.read(reinterpret_cast<char*>(out->data()), std::streamsize(size))) {
        out->clear();
        return refuse("read failed");
    }
    return true;
}

// The loader's file access: tinygltf's, but for the reader above.
void useSafeFileAccess(tg::TinyGLTF& gltf) {
    tg::FsCallbacks fsAccess{};
    fsAccess.FileExists = &tg::FileExists;
    fsAccess.ExpandFilePath = &tg::ExpandFilePath;
    fsAccess.ReadWholeFile = &readWholeFile;
    fsAccess.WriteWholeFile = &tg::WriteWholeFile;
    gltf.SetFsCallbacks(fsAccess);
}

// A JSON number as an int. tinygltf's GetNumberAsInt casts a real outside int's range, which is
// undefined (found by fuzz_gltf); such a value, or a non-number, gives `fallback`.
int intOf(const tg::Value& v, int fallback) {
    if (v.IsInt()) return v.Get<int>();
    if (!v.IsNumber()) return fallback;
    const double d = v.GetNumberAsDouble();
    return std::isfinite(d) && d >= double(INT_MIN) && d <= double(INT_MAX) ? int(d) : fallback;
}

bool isFloatImagePath(const std::string& path) {
    std::string ext = fs::path(path).extension().string();
    for (char& c : ext)
        c = char(std::tolower(static_cast<unsigned char>(c)));
    return ext == ".exr" || ext == ".hdr";
}

std::string uriDecode(const std::string& s) {
    std::string out;
    for (size_t i = 0; i < s.size(); ++i) {
        if (s[i] == '%' && i + 2 < s.size() && std::isxdigit((unsigned char)s[i + 1]) &&
            std::isxdigit((unsigned char)s[i + 2])) {
            out.push_back(char(std::stoi(s.substr(i + 1, 2), nullptr, 16)));
            i += 2;
        } else {
            out.push_back(s[i]);
        }
    }
    return out;
}

struct Loader {
    const tg::Model& model;
    const std::string baseDir;
    const GltfLoadOptions& options;
    SceneDesc& scene;
    ImageBytes& images;
    std::map<std::pair<int, int>, int> primitiveMesh; // (mesh, primitive) -> MeshDesc
    std::map<int, int> materialIndex;
    std::map<int, std::string> imagePath;
    int nodeDepth = 0;

    std::string imageFile(int imageIdx) {
        if (imageIdx < 0 || size_t(imageIdx) >= model.images.size()) return {};
        auto it = imagePath.find(imageIdx);
        if (it != imagePath.end()) return it->second;
        const tg::Image& img = model.images[imageIdx];
        std::string path;
        if (!img.uri.empty() && img.uri.rfind("data:", 0) != 0) {
            path = (fs::path(baseDir) / uriDecode(img.uri)).string();
        } else if (images.bytes.count(imageIdx)) {
            // Embedded (buffer view or data URI): give it a file of its own in the cache.
            const auto& b = images.bytes[imageIdx];
            uint64_t h = 1469598103934665603ULL;
            for (unsigned char c : b)
                h = (h ^ c) * 1099511628211ULL;
            std::string ext = img.mimeType == "image/jpeg" ? ".jpg" : ".png";
            const fs::path dir = fs::path(TextureStore::cacheDirectory()) / "embedded";
            std::error_code ec;
            fs::create_directories(dir, ec);
            char name[40];
            std::snprintf(name, sizeof(name), "%016llx", (unsigned long long)h);
            const fs::path file = dir / (std::string(name) + ext);
            if (!fs::exists(file, ec)) {
                const fs::path tmp =
                    dir / (std::string(name) + ".tmp" + std::to_string(::getpid()));
                std::ofstream out(tmp, std::ios::binary);
                out.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
                out.close();
                fs::rename(tmp, file, ec);
            }
            path = file.string();
        }
        imagePath[imageIdx] = path;
        return path;
    }

    // A texture reference from a glTF textureInfo-like object.
    int addTexture(int textureIdx, const tg::ExtensionMap& ext, const std::string& colorSpace,
                   Vec4 scale, Vec4 bias, Vec4 fallback, const std::string& what) {
        if (textureIdx < 0) return -1;
        if (size_t(textureIdx) >= model.textures.size()) {
            logWarning("glTF: " + what + " references texture " + std::to_string(textureIdx) +
                       " which does not exist; ignored");
            return -1;
        }
        const tg::Texture& tex = model.textures[textureIdx];
        TextureRef ref;
        ref.path = imageFile(tex.source);
        if (ref.path.empty()) {
            logWarning("glTF: " + what + ": texture " + std::to_string(textureIdx) +
                       " has no image");
            return -1;
        }
        ref.colorSpace = colorSpace;
        ref.flipV = false; // glTF's uv origin is the image's top-left
        ref.scale = scale;
        ref.bias = bias;
        ref.fallback = fallback;
        if (tex.sampler >= 0 && size_t(tex.sampler) < model.samplers.size()) {
            auto wrap = [](int w) {
                return w == 33071   ? TextureWrap::Clamp
                       : w == 33648 ? TextureWrap::Mirror
                                    : TextureWrap::Repeat;
            };
            ref.wrapS = wrap(model.samplers[tex.sampler].wrapS);
            ref.wrapT = wrap(model.samplers[tex.sampler].wrapT);
        }
        auto tt = ext.find("KHR_texture_transform");
        if (tt != ext.end() && tt->second.IsObject()) {
            const tg::Value& v = tt->second;
            if (v.Has("offset") && v.Get("offset").ArrayLen() == 2)
                ref.uvOffset = Vec2(float(v.Get("offset").Get(0).GetNumberAsDouble()),
                                    float(v.Get("offset").Get(1).GetNumberAsDouble()));
            if (v.Has("scale") && v.Get("scale").ArrayLen() == 2)
                ref.uvScale = Vec2(float(v.Get("scale").Get(0).GetNumberAsDouble()),
                                   float(v.Get("scale").Get(1).GetNumberAsDouble()));
            if (v.Has("rotation") && v.Get("rotation").IsNumber())
                // glTF rotates clockwise in its top-left uv frame: the same as counter-clockwise
                // here.
                ref.uvRotation = -float(v.Get("rotation").GetNumberAsDouble());
            if (!isFinite(ref.uvOffset) || !isFinite(ref.uvScale) ||
                !std::isfinite(ref.uvRotation)) {
                logWarning("glTF: " + what + ": non-finite KHR_texture_transform; ignored");
                ref.uvOffset = Vec2(0);
                ref.uvScale = Vec2(1);
                ref.uvRotation = 0;
            }
        }
        scene.textures.push_back(ref);
        return int(scene.textures.size() - 1);
    }

    NormalInput normalFromValue(const tg::Value& v, const std::string& what, NormalSpace space) {
        NormalInput n;
        if (!v.IsObject() || !v.Has("index") || !v.Get("index").IsNumber()) return n;
        tg::ExtensionMap ext;
        if (v.Has("extensions") && v.Get("extensions").IsObject())
            for (const auto& key : v.Get("extensions").Keys())
                ext[key] = v.Get("extensions").Get(key);
        // glTF's normal textures hold 0.5 n + 0.5; a float image (EXR, as the preprocessor
        // writes) holds the vectors themselves, as in USD.
        const int index = intOf(v.Get("index"), -1);
        const bool raw = index >= 0 && size_t(index) < model.textures.size() &&
                         isFloatImagePath(imageFile(model.textures[index].source));
        n.texture = addTexture(index, ext, "raw", raw ? Vec4(1) : Vec4(2, 2, 2, 1),
                               raw ? Vec4(0) : Vec4(-1, -1, -1, 0), Vec4(0, 0, 1, 1), what);
        n.space = space;
        if (v.Has("scale") && v.Get("scale").IsNumber())
            n.strength = float(v.Get("scale").GetNumberAsDouble());
        return n;
    }

    static float number(const tg::Value& obj, const char* key, float fallback) {
        if (!obj.Has(key) || !obj.Get(key).IsNumber()) return fallback;
        const float v = float(obj.Get(key).GetNumberAsDouble());
        return std::isfinite(v) ? v : fallback;
    }

    int material(int idx) {
        if (idx < 0) return -1;
        if (size_t(idx) >= model.materials.size()) {
            logWarning("glTF: material " + std::to_string(idx) +
                       " does not exist; using the fallback");
            return -1;
        }
        auto it = materialIndex.find(idx);
        if (it != materialIndex.end()) return it->second;
        const tg::Material& gm = model.materials[idx];
        const std::string what = "material '" + gm.name + "'";
        MaterialDesc m;
        m.name = gm.name.empty() ? "material" + std::to_string(idx) : gm.name;
        const auto& pbr = gm.pbrMetallicRoughness;
        Vec4 bc(1);
        for (int i = 0; i < 4 && i < int(pbr.baseColorFactor.size()); ++i)
            bc[i] = float(pbr.baseColorFactor[i]);
        if (!isFinite(Vec3(bc)) || !std::isfinite(bc.w)) bc = Vec4(1);
        m.diffuseColor.value = RGB(bc);
        m.diffuseColor.texture =
            addTexture(pbr.baseColorTexture.index, pbr.baseColorTexture.extensions, "srgb_texture",
                       bc, Vec4(0), Vec4(RGB(0.18f), 1), what + " base colour");
        const float rf = float(pbr.roughnessFactor), mf = float(pbr.metallicFactor);
        m.roughness.value = std::isfinite(rf) ? rf : 1;
        m.metallic.value = std::isfinite(mf) ? mf : 0;
        if (pbr.metallicRoughnessTexture.index >= 0) {
            const int t = addTexture(
                pbr.metallicRoughnessTexture.index, pbr.metallicRoughnessTexture.extensions, "raw",
                Vec4(1, m.roughness.value, m.metallic.value, 1), Vec4(0),
                Vec4(1, m.roughness.value, m.metallic.value, 1), what + " metallic-roughness");
            m.roughness.texture = m.metallic.texture = t;
            m.roughness.channel = 1;
            m.metallic.channel = 2;
        }
        if (gm.normalTexture.index >= 0) {
            m.normal.texture = addTexture(gm.normalTexture.index, gm.normalTexture.extensions,
                                          "raw", Vec4(2, 2, 2, 1), Vec4(-1, -1, -1, 0),
                                          Vec4(0, 0, 1, 1), what + " normal");
            m.normal.strength = float(gm.normalTexture.scale);
        }
        RGB ef(0);
        for (int i = 0; i < 3 && i < int(gm.emissiveFactor.size()); ++i)
            ef[i] = float(gm.emissiveFactor[i]);
        auto es = gm.extensions.find("KHR_materials_emissive_strength");
        if (es != gm.extensions.end()) ef *= number(es->second, "emissiveStrength", 1);
        m.emissiveColor.value = isFinite(ef) ? ef : RGB(0);
        m.emissiveColor.texture =
            addTexture(gm.emissiveTexture.index, gm.emissiveTexture.extensions, "srgb_texture",
                       Vec4(m.emissiveColor.value, 1), Vec4(0), Vec4(0), what + " emission");
        if (gm.alphaMode == "MASK" || gm.alphaMode == "BLEND") {
            m.opacity.value = bc.w;
            if (m.diffuseColor.texture >= 0) {
                m.opacity.texture = m.diffuseColor.texture;
                m.opacity.channel = 3;
            }
            if (gm.alphaMode == "MASK")
                m.opacityThreshold = std::isfinite(gm.alphaCutoff) ? float(gm.alphaCutoff) : 0.5f;
        }
        m.doubleSided = gm.doubleSided;
        m.ior.value = 1.5f;

        auto skin = gm.extensions.find(kSkinExtension);
        if (skin != gm.extensions.end() && skin->second.IsObject()) {
            const tg::Value& s = skin->second;
            m.type = MaterialType::Skin;
            m.scattering.unitsPerMm = kGltfUnitsPerMm; // unless the asset says otherwise
            const MaterialDesc def = MaterialDesc::defaultSkin();
            const NormalSpace space = s.Has("normalSpace") && s.Get("normalSpace").IsString() &&
                                              s.Get("normalSpace").Get<std::string>() == "object"
                                          ? NormalSpace::Object
                                          : NormalSpace::Tangent;
            if (s.Has("diffuseNormalTextures") && s.Get("diffuseNormalTextures").IsArray()) {
                const tg::Value& arr = s.Get("diffuseNormalTextures");
                if (arr.ArrayLen() != 3)
                    logWarning("glTF: " + what + ": " + kSkinExtension +
                               ".diffuseNormalTextures needs 3 entries (red, green, blue)");
                for (int k = 0; k < 3 && k < int(arr.ArrayLen()); ++k)
                    m.diffuseNormal[k] =
                        normalFromValue(arr.Get(k), what + " diffuse normal", space);
            }
            if (s.Has("specularNormalTexture"))
                m.specularNormal = normalFromValue(s.Get("specularNormalTexture"),
                                                   what + " specular normal", space);
            if (m.normal.present()) m.normal.space = space;
            m.specularIntensity.value =
                std::clamp(number(s, "specularIntensity", def.specularIntensity.value), 0.0f, 1.0f);
            if (s.Has("specularIntensityTexture") &&
                s.Get("specularIntensityTexture").Has("index")) {
                m.specularIntensity.texture =
                    addTexture(intOf(s.Get("specularIntensityTexture").Get("index"), -1), {}, "raw",
                               Vec4(m.specularIntensity.value), Vec4(0),
                               Vec4(m.specularIntensity.value), what + " specular intensity");
            }
            m.roughness.value = std::clamp(number(s, "roughness", def.roughness.value), 0.0f, 1.0f);
            m.roughness.texture = -1;
            m.metallic = FloatInput{0};
            m.ior.value = std::clamp(number(s, "ior", def.ior.value), 1.0f, 3.0f);
            m.roughness2 = std::clamp(number(s, "roughness2", def.roughness2), 0.0f, 1.0f);
            m.lobe2Weight = std::clamp(number(s, "lobe2Weight", 0), 0.0f, 1.0f);
            if (s.Has("shadingMode") && s.Get("shadingMode").IsString() &&
                !parseShadingMode(s.Get("shadingMode").Get<std::string>(), &m.shadingMode))
                logWarning("glTF: " + what + ": shadingMode '" +
                           s.Get("shadingMode").Get<std::string>() + "' is not " +
                           shadingModeNameList() + "; using wavelength");
            if (s.Has("displacementTexture") && s.Get("displacementTexture").IsObject()) {
                // height = (texel - midlevel) * scale, in the mesh's units, along the normal.
                const tg::Value& d = s.Get("displacementTexture");
                m.displacement.scale = number(d, "scale", 1);
                m.displacement.midlevel = number(d, "midlevel", 0);
                m.displacement.texture =
                    addTexture(d.Has("index") ? intOf(d.Get("index"), -1) : -1, {}, "raw", Vec4(1),
                               Vec4(0), Vec4(m.displacement.midlevel), what + " displacement");
            }
            if (s.Has("scattering") && s.Get("scattering").IsObject()) {
                const tg::Value& sc = s.Get("scattering");
                if (sc.Has("meanFreePathMm") && sc.Get("meanFreePathMm").ArrayLen() == 3)
                    for (int k = 0; k < 3; ++k)
                        m.scattering.meanFreePathMm[k] = std::max(
                            1e-4f, float(sc.Get("meanFreePathMm").Get(k).GetNumberAsDouble()));
                m.scattering.unitsPerMm =
                    std::max(1e-9f, number(sc, "unitsPerMm", m.scattering.unitsPerMm));
                m.scattering.eta = std::clamp(number(sc, "eta", m.scattering.eta), 1.0f, 3.0f);
                // Measured media: a named preset, or the coefficients themselves (per mm).
                if (sc.Has("preset") && sc.Get("preset").IsString() &&
                    !setMeasuredSkin(sc.Get("preset").Get<std::string>(), &m.scattering))
                    logOnce(LogLevel::Warning, "preset:" + sc.Get("preset").Get<std::string>(),
                            "glTF: scattering preset '" + sc.Get("preset").Get<std::string>() +
                                "' is not skin1 or skin2; using the albedo");
                auto rgb3 = [&](const char* key, RGB* out) {
                    if (!sc.Has(key) || sc.Get(key).ArrayLen() != 3) return false;
                    for (int k = 0; k < 3; ++k) {
                        const double v = sc.Get(key).Get(k).GetNumberAsDouble();
                        (*out)[k] = std::isfinite(v) ? std::max(0.0f, float(v)) : 0.0f;
                    }
                    return true;
                };
                const bool sp = rgb3("sigmaSPrimeMm", &m.scattering.sigmaSPrimeMm);
                const bool sa = rgb3("sigmaAMm", &m.scattering.sigmaAMm);
                if (sp || sa) m.scattering.useCoefficients = true;
            }
        }
        scene.materials.push_back(m);
        materialIndex[idx] = int(scene.materials.size() - 1);
        return materialIndex[idx];
    }

    // Reads an accessor as floats (count x comps); false with a warning when
    // it points outside its buffer.
    bool readFloats(int accIdx, int comps, std::vector<float>& out, const std::string& what) {
        if (accIdx < 0 || size_t(accIdx) >= model.accessors.size()) return false;
        const tg::Accessor& a = model.accessors[accIdx];
        const int nc = tg::GetNumComponentsInType(uint32_t(a.type));
        if (nc <= 0 || nc < comps) {
            logWarning("glTF: " + what + ": accessor " + std::to_string(accIdx) + " has " +
                       std::to_string(nc) + " components, needs " + std::to_string(comps));
            return false;
        }
        if (a.sparse.isSparse)
            logWarning("glTF: " + what + ": sparse accessors are not supported; base values used");
        if (a.bufferView < 0 || size_t(a.bufferView) >= model.bufferViews.size()) {
            out.assign(size_t(a.count) * comps, 0.0f);
            return a.count > 0;
        }
        const tg::BufferView& bv = model.bufferViews[a.bufferView];
        if (bv.buffer < 0 || size_t(bv.buffer) >= model.buffers.size()) return false;
        const tg::Buffer& buf = model.buffers[bv.buffer];
        const int compSize = tg::GetComponentSizeInBytes(uint32_t(a.componentType));
        if (compSize <= 0) return false;
        const size_t elemSize = size_t(compSize) * nc;
        const size_t stride = bv.byteStride ? bv.byteStride : elemSize;
        const size_t start = bv.byteOffset + a.byteOffset;
        if (a.count == 0) return false;
        const size_t need = start + stride * (a.count - 1) + elemSize;
        if (need > buf.data.size() || need > bv.byteOffset + bv.byteLength || stride < elemSize) {
            logWarning("glTF: " + what + ": accessor " + std::to_string(accIdx) +
                       " reads past the end of its buffer; ignored");
            return false;
        }
        out.resize(size_t(a.count) * comps);
        for (size_t i = 0; i < a.count; ++i) {
            const unsigned char* p = buf.data.data() + start + stride * i;
            for (int c = 0; c < comps; ++c) {
                const unsigned char* q = p + size_t(c) * compSize;
                float v = 0;
                switch (a.componentType) {
                case TINYGLTF_COMPONENT_TYPE_FLOAT:
                    std::memcpy(&v, q, 4);
                    break;
                case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
                    v = *q / (a.normalized ? 255.0f : 1.0f);
                    break;
                case TINYGLTF_COMPONENT_TYPE_BYTE:
                    v = std::max(float(int8_t(*q)) / (a.normalized ? 127.0f : 1.0f), -1.0f);
                    break;
                case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
                    uint16_t s;
                    std::memcpy(&s, q, 2);
                    v = s / (a.normalized ? 65535.0f : 1.0f);
                    break;
                }
                case TINYGLTF_COMPONENT_TYPE_SHORT: {
                    int16_t s;
                    std::memcpy(&s, q, 2);
                    v = std::max(s / (a.normalized ? 32767.0f : 1.0f), -1.0f);
                    break;
                }
                case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
                    uint32_t s;
                    std::memcpy(&s, q, 4);
                    v = float(s);
                    break;
                }
                default:
                    return false;
                }
                out[i * comps + c] = v;
            }
        }
        return true;
    }

    bool readIndices(int accIdx, std::vector<int>& out, const std::string& what) {
        const tg::Accessor& a = model.accessors[accIdx];
        if (a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
            a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
            a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) {
            logWarning("glTF: " + what + ": index accessor has a non-integer type");
            return false;
        }
        std::vector<float> f;
        // Unsigned ints above 2^24 do not survive float: read them directly.
        if (a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) {
            if (a.bufferView < 0 || size_t(a.bufferView) >= model.bufferViews.size()) return false;
            const tg::BufferView& bv = model.bufferViews[a.bufferView];
            if (bv.buffer < 0 || size_t(bv.buffer) >= model.buffers.size()) return false;
            const tg::Buffer& buf = model.buffers[bv.buffer];
            const size_t stride = bv.byteStride ? bv.byteStride : 4;
            const size_t start = bv.byteOffset + a.byteOffset;
            if (a.count == 0 || stride < 4 ||
                start + stride * (a.count - 1) + 4 > buf.data.size() ||
                start + stride * (a.count - 1) + 4 > bv.byteOffset + bv.byteLength) {
                logWarning("glTF: " + what + ": index accessor reads past its buffer; ignored");
                return false;
            }
            out.resize(a.count);
            for (size_t i = 0; i < a.count; ++i) {
                uint32_t v;
                std::memcpy(&v, buf.data.data() + start + stride * i, 4);
                out[i] = v > uint32_t(std::numeric_limits<int>::max()) ? -1 : int(v);
            }
            return true;
        }
        if (!readFloats(accIdx, 1, f, what)) return false;
        out.resize(f.size());
        for (size_t i = 0; i < f.size(); ++i)
            out[i] = int(f[i]);
        return true;
    }

    int primitive(int meshIdx, int primIdx) {
        auto key = std::make_pair(meshIdx, primIdx);
        auto it = primitiveMesh.find(key);
        if (it != primitiveMesh.end()) return it->second;
        const tg::Mesh& gmesh = model.meshes[meshIdx];
        const tg::Primitive& p = gmesh.primitives[primIdx];
        const std::string what = "mesh '" + gmesh.name + "' primitive " + std::to_string(primIdx);
        primitiveMesh[key] = -1;
        if (p.mode != TINYGLTF_MODE_TRIANGLES && p.mode != -1) {
            logWarning("glTF: " + what + ": only triangle primitives are rendered; skipped");
            return -1;
        }
        auto attr = [&](const char* name) {
            auto a = p.attributes.find(name);
            return a == p.attributes.end() ? -1 : a->second;
        };
        MeshDesc m;
        m.name = gmesh.name.empty() ? "mesh" + std::to_string(meshIdx) : gmesh.name;
        if (gmesh.primitives.size() > 1) m.name += "/" + std::to_string(primIdx);
        std::vector<float> f;
        if (!readFloats(attr("POSITION"), 3, f, what + " POSITION")) {
            logWarning("glTF: " + what + ": no usable POSITION; skipped");
            return -1;
        }
        m.positions.resize(f.size() / 3);
        std::memcpy(m.positions.data(), f.data(), f.size() * sizeof(float));
        const size_t nv = m.positions.size();
        if (readFloats(attr("NORMAL"), 3, f, what + " NORMAL") && f.size() == nv * 3) {
            m.normals.resize(nv);
            std::memcpy(m.normals.data(), f.data(), f.size() * sizeof(float));
        }
        if (readFloats(attr("TEXCOORD_0"), 2, f, what + " TEXCOORD_0") && f.size() == nv * 2) {
            m.uvs.resize(nv);
            std::memcpy(m.uvs.data(), f.data(), f.size() * sizeof(float));
        }
        if (readFloats(attr("TANGENT"), 4, f, what + " TANGENT") && f.size() == nv * 4) {
            m.tangents.resize(nv);
            std::memcpy(m.tangents.data(), f.data(), f.size() * sizeof(float));
        }
        if (attr("COLOR_0") >= 0 && readFloats(attr("COLOR_0"), 3, f, what + " COLOR_0") &&
            f.size() == nv * 3) {
            MeshPrimvar colors; // kVertexColorSlot: tints the base colour
            colors.values.reserve(nv);
            for (size_t v = 0; v < nv; ++v)
                colors.values.emplace_back(f[3 * v], f[3 * v + 1], f[3 * v + 2], 0);
            m.primvars.push_back(std::move(colors));
        }
        if (p.indices >= 0) {
            if (size_t(p.indices) >= model.accessors.size() ||
                !readIndices(p.indices, m.faceVertexIndices, what)) {
                logWarning("glTF: " + what + ": unusable indices; skipped");
                return -1;
            }
        } else {
            m.faceVertexIndices.resize(nv - nv % 3);
            for (size_t i = 0; i < m.faceVertexIndices.size(); ++i)
                m.faceVertexIndices[i] = int(i);
        }
        if (m.faceVertexIndices.size() % 3)
            logWarning("glTF: " + what +
                       ": index count is not a multiple of 3; the tail is ignored");
        m.faceVertexIndices.resize(m.faceVertexIndices.size() - m.faceVertexIndices.size() % 3);
        m.faceVertexCounts.assign(m.faceVertexIndices.size() / 3, 3);
        m.material = material(p.material);
        m.scheme = options.refineLevel > 0 ? options.scheme : SubdivScheme::None;
        m.refineLevel = options.refineLevel;
        if (gmesh.extras.IsObject() && gmesh.extras.Has("dermis")) {
            const tg::Value& d = gmesh.extras.Get("dermis");
            if (d.Has("refineLevel") && d.Get("refineLevel").IsNumber()) {
                const double level = d.Get("refineLevel").GetNumberAsDouble();
                m.refineLevel = std::isfinite(level) ? int(std::clamp(level, 0.0, 8.0)) : 0;
                if (m.scheme == SubdivScheme::None) m.scheme = SubdivScheme::Loop;
            }
            if (d.Has("scheme") && d.Get("scheme").IsString()) {
                const std::string s = d.Get("scheme").Get<std::string>();
                m.scheme = s == "catmullClark" ? SubdivScheme::CatmullClark
                           : s == "loop"       ? SubdivScheme::Loop
                           : s == "bilinear"   ? SubdivScheme::Bilinear
                                               : SubdivScheme::None;
            }
        }
        scene.meshes.push_back(std::move(m));
        primitiveMesh[key] = int(scene.meshes.size() - 1);
        return primitiveMesh[key];
    }

    Mat4 localMatrix(const tg::Node& n) {
        if (n.matrix.size() == 16) {
            Mat4 m;
            for (int i = 0; i < 16; ++i)
                m[i / 4][i % 4] = float(n.matrix[i]);
            return m;
        }
        Mat4 t(1), r(1), s(1);
        if (n.translation.size() == 3)
            t = glm::translate(Mat4(1), Vec3(float(n.translation[0]), float(n.translation[1]),
                                             float(n.translation[2])));
        if (n.rotation.size() == 4) {
            glm::quat q(float(n.rotation[3]), float(n.rotation[0]), float(n.rotation[1]),
                        float(n.rotation[2]));
            const float len = glm::length(q);
            r = len > 0 && std::isfinite(len) ? glm::mat4_cast(q / len) : Mat4(1);
        }
        if (n.scale.size() == 3)
            s = glm::scale(Mat4(1), Vec3(float(n.scale[0]), float(n.scale[1]), float(n.scale[2])));
        return t * r * s;
    }

    void node(int idx, const Mat4& parent, std::vector<bool>& onPath) {
        if (idx < 0 || size_t(idx) >= model.nodes.size()) return;
        if (onPath[idx]) {
            logWarning("glTF: node " + std::to_string(idx) +
                       " is its own ancestor (a cycle); skipped");
            return;
        }
        onPath[idx] = true;
        const tg::Node& n = model.nodes[idx];
        const Mat4 xf = parent * localMatrix(n);
        if (n.mesh >= 0 && size_t(n.mesh) < model.meshes.size()) {
            for (size_t p = 0; p < model.meshes[n.mesh].primitives.size(); ++p) {
                const int mi = primitive(n.mesh, int(p));
                if (mi < 0) continue;
                InstanceDesc inst;
                inst.mesh = mi;
                inst.transform = xf;
                inst.primId = uint32_t(idx);
                inst.instanceId = uint32_t(scene.instances.size());
                scene.instances.push_back(inst);
            }
        }
        if (n.camera >= 0 && size_t(n.camera) < model.cameras.size()) {
            const tg::Camera& c = model.cameras[n.camera];
            CameraDesc cd;
            cd.cameraToWorld = xf;
            if (c.type == "orthographic") {
                cd.orthographic = true;
                cd.useScreenWindow = true;
                cd.screenMin = Vec2(-float(c.orthographic.xmag), -float(c.orthographic.ymag));
                cd.screenMax = -cd.screenMin;
                cd.nearClip = float(c.orthographic.znear);
                cd.farClip = float(c.orthographic.zfar);
            } else {
                cd.verticalFovDegrees = float(c.perspective.yfov * 180.0 / kPi);
                cd.nearClip = float(c.perspective.znear);
                cd.farClip = c.perspective.zfar > 0 ? float(c.perspective.zfar) : 1e30f;
            }
            scene.cameras.push_back(cd);
            scene.cameraNames.push_back(c.name.empty() ? n.name : c.name);
        }
        auto le = n.extensions.find("KHR_lights_punctual");
        if (le != n.extensions.end() && le->second.Has("light")) {
            const int li = intOf(le->second.Get("light"), -1);
            if (li >= 0 && size_t(li) < model.lights.size()) {
                const tg::Light& gl = model.lights[li];
                LightDesc l;
                l.name = gl.name.empty() ? "light" + std::to_string(li) : gl.name;
                l.transform = xf;
                l.color = gl.color.size() == 3
                              ? RGB(float(gl.color[0]), float(gl.color[1]), float(gl.color[2]))
                              : RGB(1);
                l.intensity = float(gl.intensity);
                if (gl.type == "directional") {
                    l.type = LightType::Distant; // lux: irradiance
                    l.angleDegrees = 0;
                } else {
                    if (gl.type == "spot")
                        logOnce(LogLevel::Warning, "gltf-spot",
                                "glTF: spot lights are rendered as point lights (no cone)");
                    l.type = LightType::Sphere; // candela: radiant intensity of a point
                    l.radius = 0;
                    // glTF candela are photometric (683 lm/W); the renderer works in watts-like
                    // units.
                    l.intensity = float(gl.intensity) * 4 * kPi / 683.0f;
                }
                scene.lights.push_back(l);
            } else {
                logWarning("glTF: node " + std::to_string(idx) + " references a missing light");
            }
        }
        if (++nodeDepth < 256) {
            for (int c : n.children)
                node(c, xf, onPath);
        } else {
            logWarning("glTF: node hierarchy deeper than 256 levels; truncated");
        }
        --nodeDepth;
        onPath[idx] = false;
    }
};

std::string finishLoad(bool ok, const std::string& err, const std::string& warn,
                       const std::string& label, const tg::Model& model, const std::string& baseDir,
                       const GltfLoadOptions& options, SceneDesc* scene, ImageBytes& images) {
    if (!warn.empty()) {
        std::string w = warn;
        while (!w.empty() && (w.back() == '\n'))
            w.pop_back();
        logWarning("glTF '" + label + "': " + w);
    }
    if (!ok) {
        std::string e = err;
        while (!e.empty() && e.back() == '\n')
            e.pop_back();
        return "glTF '" + label + "': invalid (" + (e.empty() ? std::string("parse error") : e) +
               ")";
    }
    SceneDesc out;
    Loader loader{model, baseDir, options, out, images, {}, {}, {}, 0};
    std::vector<bool> onPath(model.nodes.size(), false);
    int sceneIdx = model.defaultScene >= 0 ? model.defaultScene : 0;
    if (!model.scenes.empty() && size_t(sceneIdx) < model.scenes.size()) {
        for (int n : model.scenes[sceneIdx].nodes)
            loader.node(n, Mat4(1), onPath);
    } else {
        // No scene: every root node.
        std::vector<bool> isChild(model.nodes.size(), false);
        for (const auto& n : model.nodes)
            for (int c : n.children)
                if (c >= 0 && size_t(c) < isChild.size()) isChild[c] = true;
        for (size_t i = 0; i < model.nodes.size(); ++i)
            if (!isChild[i]) loader.node(int(i), Mat4(1), onPath);
    }
    if (out.instances.empty()) return "glTF '" + label + "': no renderable mesh";
    *scene = std::move(out);
    return {};
}

} // namespace

std::string loadGltf(const std::string& path, const GltfLoadOptions& options, SceneDesc* scene) {
    std::error_code ec;
    if (!fs::exists(path, ec)) return "glTF '" + path + "': file not found";
    tg::TinyGLTF gltf;
    useSafeFileAccess(gltf);
    ImageBytes images;
    gltf.SetImageLoader(keepImageBytes, &images);
    tg::Model model;
    images.model = &model;
    std::string err, warn;
    std::string ext = fs::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    const bool ok = ext == ".glb" ? gltf.LoadBinaryFromFile(&model, &err, &warn, path)
                                  : gltf.LoadASCIIFromFile(&model, &err, &warn, path);
    return finishLoad(ok, err, warn, path, model, fs::path(path).parent_path().string(), options,
                      scene, images);
}

std::string loadGltfFromMemory(const unsigned char* data, size_t size, const std::string& baseDir,
                               const GltfLoadOptions& options, SceneDesc* scene) {
    tg::TinyGLTF gltf;
    useSafeFileAccess(gltf);
    ImageBytes images;
    gltf.SetImageLoader(keepImageBytes, &images);
    tg::Model model;
    images.model = &model;
    std::string err, warn;
    const bool glb = size >= 4 && std::memcmp(data, "glTF", 4) == 0;
    const bool ok =
        glb ? gltf.LoadBinaryFromMemory(&model, &err, &warn, data, unsigned(size), baseDir)
            : gltf.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(data),
                                       unsigned(size), baseDir);
    return finishLoad(ok, err, warn, "<memory>", model, baseDir, options, scene, images);
}

} // namespace dermis
