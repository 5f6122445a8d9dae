#include "core/image.h"

#include <gtest/gtest.h>

#include <filesystem>

using namespace dermis;

TEST(Image, ReadingRefusesImagesOverTheMemoryLimit) {
    const std::string path =
        (std::filesystem::temp_directory_path() / "dermis-test-limit.exr").string();
    ASSERT_EQ(writeImageAtomic(path, Image(64, 64, 3, 0.25f)), "");
    Image img;
    const size_t before = imageMemoryLimit();
    setImageMemoryLimit(1024);
    const ImageReadResult refused = readImage(path, img);
    setImageMemoryLimit(before);
    EXPECT_FALSE(refused.ok);
    EXPECT_NE(refused.error.find("over the limit"), std::string::npos) << refused.error;
    EXPECT_TRUE(img.empty()); // nothing allocated, nothing half-read
    const ImageReadResult read = readImage(path, img);
    EXPECT_TRUE(read.ok) << read.error;
    EXPECT_EQ(img.width, 64);
    std::filesystem::remove(path);
}
