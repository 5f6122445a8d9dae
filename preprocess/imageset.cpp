#include "imageset.h"

#include "shading/color.h"

#include <cmath>
#include <filesystem>
#include <map>

namespace dermis {

namespace fs = std::filesystem;

std::vector<std::string> ImageSetPaths::all() const {
    std::vector<std::string> out;
    for (const auto* group : {&cross, &parallel})
        for (const std::string& p : *group)
            if (!p.empty()) out.push_back(p);
    if (!view.empty()) out.push_back(view);
    return out;
}

ImageSetPaths findImageSet(const std::string& directory, std::vector<std::string>& errors) {
    ImageSetPaths paths;
    std::error_code ec;
    if (!fs::is_directory(directory, ec)) {
        errors.push_back("input '" + directory + "': not a directory");
        return paths;
    }
    // Stem -> files with that stem; two candidates for one role are ambiguous.
    std::map<std::string, std::vector<std::string>> byStem;
    for (const auto& entry : fs::directory_iterator(directory, ec))
        if (entry.is_regular_file(ec) && entry.path().filename().string()[0] != '.')
            byStem[entry.path().stem().string()].push_back(entry.path().string());
    auto pick = [&](const std::string& stem) -> std::string {
        const auto it = byStem.find(stem);
        if (it == byStem.end()) return {};
        if (it->second.size() > 1) {
            errors.push_back("input '" + directory + "': several files for '" + stem + "' (" +
                             it->second[0] + ", " + it->second[1] + ")");
            return {};
        }
        return it->second[0];
    };
    for (int p = 0; p < kPatternCount; ++p) {
        paths.cross[p] = pick(std::string("cross_") + kPatternNames[p]);
        paths.parallel[p] = pick(std::string("parallel_") + kPatternNames[p]);
    }
    paths.view = pick("view");
    return paths;
}

std::vector<std::string> missingImages(const ImageSetPaths& paths, const std::string& where) {
    std::vector<std::string> errors;
    for (int p = 0; p < kPatternCount; ++p)
        if (paths.cross[p].empty())
            errors.push_back((where.empty() ? std::string() : "input '" + where + "': ") +
                             "missing image 'cross_" + kPatternNames[p] +
                             "' (a capture needs cross_c, cross_x, cross_y and cross_z)");
    return errors;
}

namespace {

float maxFinite(const Image& img) {
    float m = 0.0f;
    for (size_t i = 0; i < img.pixels.size(); i += img.channels)
        for (int c = 0; c < std::min(3, img.channels); ++c)
            if (std::isfinite(img.pixels[i + c])) m = std::max(m, img.pixels[i + c]);
    return m;
}

} // namespace

std::vector<std::string> validateImageSet(const ImageSet& set) {
    std::vector<std::string> errors;
    struct Entry {
        const Image* image;
        std::string name;
    };
    std::vector<Entry> photos;
    for (int p = 0; p < kPatternCount; ++p)
        photos.push_back({&set.cross[p], set.crossNames[p].empty()
                                             ? std::string("cross_") + kPatternNames[p]
                                             : set.crossNames[p]});
    int parallelCount = 0;
    for (int p = 0; p < kPatternCount; ++p)
        parallelCount += !set.parallel[p].empty();
    if (parallelCount > 0)
        for (int p = 0; p < kPatternCount; ++p) {
            const std::string name = set.parallelNames[p].empty()
                                         ? std::string("parallel_") + kPatternNames[p]
                                         : set.parallelNames[p];
            if (set.parallel[p].empty())
                errors.push_back("image '" + name +
                                 "': missing (the parallel-polarised set needs all of c, x, y, z)");
            else
                photos.push_back({&set.parallel[p], name});
        }
    const Image& ref = set.cross[kPatternC];
    const std::string refName = photos[0].name;
    float brightest = 0.0f;
    for (const Entry& e : photos) {
        if (e.image->empty()) {
            errors.push_back("image '" + e.name + "': missing");
            continue;
        }
        if (e.image->channels < 3) {
            errors.push_back("image '" + e.name + "': " + std::to_string(e.image->channels) +
                             " channel(s), need at least 3 (RGB)");
            continue;
        }
        if (!ref.empty() && (e.image->width != ref.width || e.image->height != ref.height))
            errors.push_back("image '" + e.name + "': size " + std::to_string(e.image->width) +
                             "x" + std::to_string(e.image->height) + " differs from '" + refName +
                             "' (" + std::to_string(ref.width) + "x" + std::to_string(ref.height) +
                             ")");
        brightest = std::max(brightest, maxFinite(*e.image));
    }
    if (!errors.empty()) return errors;
    // All dark: the lights of that pattern did not fire, or the file is black.
    for (const Entry& e : photos) {
        const float m = maxFinite(*e.image);
        if (!(m > 1e-3f * brightest) || !(m > 0.0f))
            errors.push_back("image '" + e.name + "': all dark (brightest value " +
                             std::to_string(m) + ", the set reaches " + std::to_string(brightest) +
                             ")");
    }
    if (!set.view.empty()) {
        const std::string name = set.viewName.empty() ? "view" : set.viewName;
        if (set.view.channels < 3)
            errors.push_back("image '" + name + "': " + std::to_string(set.view.channels) +
                             " channel(s), need 3 (view direction x, y, z)");
        else if (set.view.width != ref.width || set.view.height != ref.height)
            errors.push_back("image '" + name + "': size " + std::to_string(set.view.width) + "x" +
                             std::to_string(set.view.height) + " differs from '" + refName + "'");
    }
    return errors;
}

bool loadImageSet(const ImageSetPaths& paths, const std::string& colorSpace, ImageSet& out,
                  std::vector<std::string>& errors) {
    const size_t errorsBefore = errors.size();
    ImageSet set;
    auto load = [&](const std::string& path, Image& img, bool isPhoto) {
        if (path.empty()) return;
        const ImageReadResult r = readImage(path, img);
        if (!r.ok) {
            errors.push_back(r.error);
            img = Image();
            return;
        }
        if (!isPhoto) { // the view image is data, encoded like a normal map in integer files
            if (!r.isFloat)
                for (float& v : img.pixels)
                    v = 2.0f * v - 1.0f;
            return;
        }
        if (!r.isFloat) set.integerSource = true;
        const std::string cs = !colorSpace.empty() ? colorSpace : r.isFloat ? "" : "sRGB";
        if (cs.empty()) return;
        const std::string err = ColorManager::instance().toSceneLinear(img, cs);
        if (!err.empty()) errors.push_back("image '" + path + "': " + err);
    };
    const std::vector<std::string> missing = missingImages(paths, "");
    errors.insert(errors.end(), missing.begin(), missing.end());
    for (int p = 0; p < kPatternCount; ++p) {
        set.crossNames[p] = paths.cross[p];
        set.parallelNames[p] = paths.parallel[p];
        load(paths.cross[p], set.cross[p], true);
        load(paths.parallel[p], set.parallel[p], true);
    }
    set.viewName = paths.view;
    load(paths.view, set.view, false);
    if (errors.size() > errorsBefore) return false;
    const std::vector<std::string> problems = validateImageSet(set);
    errors.insert(errors.end(), problems.begin(), problems.end());
    if (!problems.empty()) return false;
    out = std::move(set);
    return true;
}

} // namespace dermis
