#include "core/image.h"

#include <gtest/gtest.h>

#include <filesystem>

using namespace dermis;

TEST(Image, ReadingRefusesImagesOverTheMemoryLimit) {
    // EXR is refused from its header (OpenEXR sizes buffers on opening), PNG after opening.
    for (const char* ext : {".exr", ".png"}) {
        const std::string path =
            (std::filesystem::temp_directory_path() / (std::string("dermis-test-limit") + ext))
                .string();
        ASSERT_EQ(writeImageAtomic(path, Image(64, 64, 3, 0.25f)), "");
        Image img;
        const size_t before = imageMemoryLimit();
        setImageMemoryLimit(1024);
        const ImageReadResult refused = readImage(path, img);
        setImageMemoryLimit(before);
        EXPECT_FALSE(refused.ok) << ext;
        EXPECT_NE(refused.error.find("over the limit"), std::string::npos) << refused.error;
        EXPECT_EQ(refused.error.find("corrupt"), std::string::npos) << refused.error;
        EXPECT_TRUE(img.empty()); // nothing allocated, nothing half-read
        const ImageReadResult read = readImage(path, img);
        EXPECT_TRUE(read.ok) << read.error;
        EXPECT_EQ(img.width, 64);
        // Converted from the file's format (8-bit PNG: whatever encoding the writer chose).
        if (std::string(ext) == ".exr")
            EXPECT_FLOAT_EQ(img.at(10, 10)[1], 0.25f);
        else
            EXPECT_GT(img.at(10, 10)[1], 0.2f);
        std::filesystem::remove(path);
    }
}
