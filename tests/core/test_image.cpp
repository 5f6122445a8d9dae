#include "core/image.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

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

TEST(Image, ReadingRefusesAnExrWhoseAttributeNameOpenExrWouldMisread) {
    // OpenEXR reads 31 characters of a name and the rest as the type and size that follow: a
    // size of gigabytes made of text. The header must be refused before OpenEXR sees it.
    const std::string path =
        (std::filesystem::temp_directory_path() / "dermis-test-long-name.exr").string();
    {
        std::ofstream f(path, std::ios::binary);
        f.write("\x76\x2f\x31\x01\x02\x00\x00\x00", 8);
        const std::string name(40, 'a');
        f << name << '\0' << "string" << '\0';
        f.write("\x04\x00\x00\x00", 4);
        f << "abcd" << '\0';
    }
    Image img;
    const ImageReadResult r = readImage(path, img);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("longer than 31 characters"), std::string::npos) << r.error;
    std::filesystem::remove(path);
}

TEST(Image, ReadingRefusesAnExrWhoseChannelListDisagreesWithItsSize) {
    // OpenEXR reads a channel list up to its terminator, whatever size the file gives, and
    // then reads the next attribute from there: a header where the two differ is refused.
    const std::string path =
        (std::filesystem::temp_directory_path() / "dermis-test-chlist.exr").string();
    {
        std::ofstream f(path, std::ios::binary);
        f.write("\x76\x2f\x31\x01\x02\x00\x00\x00", 8);
        f << "channels" << '\0' << "chlist" << '\0';
        f.write("\x1c\x00\x00\x00", 4); // 28 bytes claimed; the entries and terminator take 19
        f << 'R' << '\0';
        f.write("\x01\x00\x00\x00\x00\x00\x00\x00\x01\x00\x00\x00\x01\x00\x00\x00", 16);
        f << '\0' << std::string(9, 'x') << '\0';
    }
    Image img;
    const ImageReadResult r = readImage(path, img);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("entries take 19"), std::string::npos) << r.error;
    std::filesystem::remove(path);
}
