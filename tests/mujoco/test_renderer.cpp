// Headless rendering: a frame of the standing humanoid, PNG files, filmstrips and MP4 videos.
// Skipped only when no OSMesa context can be created on this machine.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <set>

#include "mcpc/mujoco/renderer.hpp"
#include "mcpc/mujoco/scene.hpp"
#include "mujoco_test_util.hpp"

namespace mcpc::sim {
namespace {

std::string temp_path(const std::string& name) {
  return ::testing::TempDir() + "mcpc_test_renderer_" + name;
}

/// Width and height from a PNG file's IHDR chunk (bytes 16-23, big endian); {-1, -1} if not PNG.
std::pair<long, long> png_size(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  unsigned char h[24] = {};
  in.read(reinterpret_cast<char*>(h), sizeof(h));
  const unsigned char signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (!in || !std::equal(signature, signature + 8, h)) return {-1, -1};
  auto be32 = [&](int o) {
    return (long(h[o]) << 24) | (long(h[o + 1]) << 16) | (long(h[o + 2]) << 8) | long(h[o + 3]);
  };
  return {be32(16), be32(20)};
}

std::size_t distinct_colours(const Image& image) {
  std::set<unsigned> colours;
  for (std::size_t i = 0; i + 2 < image.rgb.size(); i += 3)
    colours.insert(unsigned(image.rgb[i]) << 16 | unsigned(image.rgb[i + 1]) << 8 |
                   image.rgb[i + 2]);
  return colours.size();
}

class Renderer : public ::testing::Test {
 protected:
  Renderer() : robot_(test::humanoid_params()) {
    robot_.reset(robot_.keyframe_configuration("crouch"));
  }
  /// The renderer, or nullptr with the reason when OSMesa is unavailable.
  std::unique_ptr<OffscreenRenderer> make(int w, int h, std::string& why,
                                          const RenderOptions& o = {}) {
    try {
      return std::make_unique<OffscreenRenderer>(robot_.model(), w, h, o);
    } catch (const RenderContextError& e) {
      why = e.what();
      return nullptr;
    }
  }
  MujocoRobot robot_;
};

TEST_F(Renderer, StandingRobotFrameIsAPicture) {
  std::string why;
  auto renderer = make(320, 240, why);
  if (!renderer) GTEST_SKIP() << why;
  const Image& image = renderer->render(robot_.data(), tracking_view(robot_.ground_truth().com));
  ASSERT_EQ(image.width, 320);
  ASSERT_EQ(image.height, 240);
  ASSERT_EQ(image.rgb.size(), 320u * 240u * 3u);
  // Floor checker, shading of the robot, background: many colours; the robot (grey, in the
  // middle) differs from the top-left corner (sky).
  EXPECT_GT(distinct_colours(image), 50u);
  auto pixel = [&](int x, int y) {
    const std::size_t i = (static_cast<std::size_t>(y) * 320 + x) * 3;
    return Vector3d(image.rgb[i], image.rgb[i + 1], image.rgb[i + 2]);
  };
  EXPECT_GT((pixel(160, 100) - pixel(2, 2)).norm(), 30.0);
  const std::string path = temp_path("frame.png");
  write_png(path, image);
  const auto size = png_size(path);
  EXPECT_EQ(size.first, 320);
  EXPECT_EQ(size.second, 240);
  std::remove(path.c_str());
}

TEST_F(Renderer, TimePerVgaFrame) {
  std::string why;
  for (const bool quality : {false, true}) {
    RenderOptions o;
    o.shadows = quality;
    o.multisamples = quality ? 4 : 0;
    auto renderer = make(640, 480, why, o);
    if (!renderer) GTEST_SKIP() << why;
    const CameraView view = tracking_view(robot_.ground_truth().com);
    renderer->render(robot_.data(), view);  // warm-up (shader compilation, texture upload)
    const int n = 10;
    const auto start = std::chrono::steady_clock::now();
    std::size_t colours = 0;
    for (int i = 0; i < n; ++i)
      colours += distinct_colours(renderer->render(robot_.data(), view)) > 50;
    const double ms =
        1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / n;
    std::printf("[ timing   ] 640x480 frame (%s): %.1f ms\n",
                quality ? "shadows, 4x MSAA" : "defaults", ms);
    EXPECT_EQ(colours, static_cast<std::size_t>(n));
    EXPECT_LT(ms, 2000.0);  // a broken context (software fallback of a fallback) is far slower
  }
}

TEST_F(Renderer, SceneCameraAndFilmstrip) {
  std::string why;
  // The generated scene of walk_stairs, from its camera.
  SceneOptions so;
  so.robot_mjcf = test::model_dir() + "/mcpc_humanoid_robot.xml";
  MujocoRobotParams p = test::humanoid_params();
  p.scene_path.clear();
  p.scene_xml = make_scene_xml(motion::load_motion_file(test::motion_path("walk_stairs")), so);
  MujocoRobot robot(p);
  robot.reset(robot.keyframe_configuration("crouch"));
  std::unique_ptr<OffscreenRenderer> renderer;
  try {
    renderer = std::make_unique<OffscreenRenderer>(robot.model(), 160, 120);
  } catch (const RenderContextError& e) {
    GTEST_SKIP() << e.what();
  }
  Filmstrip strip(3);
  const JointCommands cmd = robot.keyframe_command("crouch");
  const Image first = renderer->render(robot.data(), std::string("mcpc_overview"));
  for (int i = 0; i < 5; ++i) {
    strip.add(renderer->render(robot.data(), std::string("mcpc_overview")));
    test::hold(robot, cmd, 0.02);
  }
  EXPECT_GT(distinct_colours(renderer->render(robot.data(), std::string("mcpc_overview"))), 50u);
  const Image tiled = strip.compose();
  EXPECT_EQ(tiled.width, 3 * 160);
  EXPECT_EQ(tiled.height, 2 * 120);
  // Tile 0 is the first frame; the sixth tile (no frame) is black.
  for (int y = 0; y < 120; ++y) {
    ASSERT_EQ(std::memcmp(tiled.rgb.data() + static_cast<std::size_t>(y) * 480 * 3,
                          first.rgb.data() + static_cast<std::size_t>(y) * 160 * 3, 160 * 3),
              0)
        << "row " << y;
  }
  std::size_t black = 0;
  for (int y = 120; y < 240; ++y) {
    for (int x = 320; x < 480; ++x) {
      const std::size_t i = (static_cast<std::size_t>(y) * 480 + x) * 3;
      black += tiled.rgb[i] == 0 && tiled.rgb[i + 1] == 0 && tiled.rgb[i + 2] == 0;
    }
  }
  EXPECT_EQ(black, 160u * 120u);
  const std::string path = temp_path("strip.png");
  strip.write_png(path);
  const auto size = png_size(path);
  EXPECT_EQ(size.first, 480);
  EXPECT_EQ(size.second, 240);
  std::remove(path.c_str());
  EXPECT_THROW(strip.add(Image{2, 2, std::vector<unsigned char>(12, 0)}), std::invalid_argument);
  EXPECT_THROW(renderer->render(robot.data(), std::string("no_camera")), std::invalid_argument);
}

TEST_F(Renderer, VideoThroughFfmpeg) {
  if (!VideoWriter::ffmpeg_available()) GTEST_SKIP() << "ffmpeg is not on PATH";
  std::string why;
  auto renderer = make(161, 121, why);  // odd sizes: the writer pads for yuv420p
  if (!renderer) GTEST_SKIP() << why;
  const std::string path = temp_path("video.mp4");
  {
    VideoWriter video(path, 161, 121, 25.0);
    for (int i = 0; i < 10; ++i)
      video.write(renderer->render(robot_.data(), CameraView{}));
    EXPECT_EQ(video.frames(), 10);
    video.close();
  }
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  ASSERT_TRUE(in.good());
  EXPECT_GT(static_cast<long>(in.tellg()), 1000);
  // An MP4 starts with an "ftyp" box.
  in.seekg(4);
  char box[4] = {};
  in.read(box, 4);
  EXPECT_EQ(std::string(box, 4), "ftyp");
  std::remove(path.c_str());
  VideoWriter small(temp_path("bad.mp4"), 16, 16, 25.0);
  EXPECT_THROW(small.write(Image{2, 2, std::vector<unsigned char>(12, 0)}), std::invalid_argument);
}

}  // namespace
}  // namespace mcpc::sim
