// Renders a short recorded match in headless Chromium and checks the screenshot shows the field
// and the ball. Skips when Chromium is not installed.
#include <gtest/gtest.h>
#include <png.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace {

std::string find_chromium() {
  for (const char* name : {"chromium", "chromium-browser", "google-chrome"}) {
    const std::string cmd = std::string("command -v ") + name + " >/dev/null 2>&1";
    if (std::system(cmd.c_str()) == 0) return name;
  }
  return {};
}

struct Image {
  unsigned width = 0, height = 0;
  std::vector<unsigned char> rgba;
};

bool read_png(const std::string& path, Image& img) {
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&png, path.c_str())) return false;
  png.format = PNG_FORMAT_RGBA;
  img.width = png.width;
  img.height = png.height;
  img.rgba.resize(PNG_IMAGE_SIZE(png));
  const bool ok = png_image_finish_read(&png, nullptr, img.rgba.data(), 0, nullptr) != 0;
  png_image_free(&png);
  return ok;
}

std::size_t count_near(const Image& img, int r, int g, int b, int tol) {
  std::size_t n = 0;
  for (std::size_t i = 0; i + 3 < img.rgba.size(); i += 4)
    if (std::abs(img.rgba[i] - r) <= tol && std::abs(img.rgba[i + 1] - g) <= tol && std::abs(img.rgba[i + 2] - b) <= tol)
      ++n;
  return n;
}

TEST(Viewer, HeadlessChromiumRendersFieldRobotsAndBall) {
  const std::string chromium = find_chromium();
  if (chromium.empty()) GTEST_SKIP() << "chromium not installed (scripts/install-deps.sh installs it)";
  const auto dir = std::filesystem::temp_directory_path() / ("roleswap_viewer_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "profile");
  const auto html = dir / "match.html", shot = dir / "shot.png";
  const std::string sim = std::string(ROLESWAP_SIM_CLI) + " --seconds 3 --seed 5 --json /dev/null --record " + html.string();
  ASSERT_EQ(std::system(sim.c_str()), 0);
  const std::string cmd = "timeout 120 " + chromium +
                          " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run"
                          " --disable-background-networking --disable-component-update --disable-sync"
                          " --user-data-dir=" + (dir / "profile").string() +
                          " --screenshot=" + shot.string() + " --window-size=1100,800 file://" + html.string() +
                          " >/dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << cmd;
  Image img;
  ASSERT_TRUE(read_png(shot.string(), img)) << "no readable screenshot at " << shot;
  EXPECT_EQ(img.width, 1100u);
  EXPECT_EQ(img.height, 800u);
  const std::size_t pixels = std::size_t{img.width} * img.height;
  const std::size_t grass = count_near(img, 0x2e, 0x8b, 0x3a, 12);
  const std::size_t ball = count_near(img, 0xff, 0x8c, 0x00, 20);
  const std::size_t home = count_near(img, 0x3c, 0xd0, 0xff, 20);
  const std::size_t away = count_near(img, 0xff, 0x5c, 0xe1, 20);
  EXPECT_GT(grass, pixels / 4) << "the green field should fill much of the page";
  EXPECT_GT(ball, 100u) << "the orange ball should be drawn";
  EXPECT_LT(ball, 5000u) << "the ball is small";
  EXPECT_GT(home, 50u) << "home (cyan) robots";
  EXPECT_GT(away, 50u) << "away (magenta) robots";
  std::filesystem::remove_all(dir);
}

}  // namespace
