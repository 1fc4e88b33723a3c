// Headless rendering of a MuJoCo scene (not real-time): an OSMesa (software OpenGL) context,
// MuJoCo's offscreen buffer, RGB frames top row first; PNG files (libpng), filmstrips (frames
// tiled into one PNG) and MP4 videos (raw frames piped to ffmpeg).
//
// Cost on the development machine (llvmpipe): about 26 ms per 640 x 480 frame with the defaults
// (no shadows, no reflections, no multisampling); shadows and 4x multisampling cost several times
// that (docs/mujoco.md).
#pragma once

#include <mujoco/mujoco.h>

#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "mcpc/config/params.hpp"
#include "mcpc/math/types.hpp"
#include "mcpc/sim/child_process.hpp"

struct osmesa_context;  // GL/osmesa.h: typedef struct osmesa_context* OSMesaContext

namespace mcpc::sim {

/// An RGB image, 3 bytes per pixel, rows top to bottom.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<unsigned char> rgb;  ///< width * height * 3
};

/// A free camera (MuJoCo's mjCAMERA_FREE): it looks along forward = (cos(el) cos(az),
/// cos(el) sin(az), sin(el)) from lookat - distance * forward. azimuth [deg] about the world z axis
/// (90 = looking along +y, from the -y side); elevation [deg], negative = from above.
struct CameraView {
  Vector3d lookat = Vector3d(0.0, 0.0, 0.9);
  double distance = 3.5;
  double azimuth = 120.0;
  double elevation = -15.0;
};

/// `view` looking at `point` (the CoM, the base) instead of its own lookat.
inline CameraView tracking_view(const Vector3d& point, const CameraView& view = {}) {
  CameraView out = view;
  out.lookat = point;
  return out;
}

/// A camera that follows a point smoothly: the lookat is low-pass filtered with time constant
/// `time_constant` [s] (0 = follow exactly), so a walking robot does not shake the picture.
class CameraTracker {
 public:
  explicit CameraTracker(const CameraView& view = {}, double time_constant = 0.5)
      : view_(view), time_constant_(time_constant) {}
  /// Moves the lookat toward `point` over dt [s]; the first call jumps to it.
  const CameraView& update(const Vector3d& point, double dt) noexcept {
    if (first_ || time_constant_ <= 0.0) {
      view_.lookat = point;
      first_ = false;
    } else {
      const double a = dt / (time_constant_ + dt);
      view_.lookat += a * (point - view_.lookat);
    }
    return view_;
  }
  const CameraView& view() const noexcept { return view_; }

 private:
  CameraView view_;
  double time_constant_;
  bool first_ = true;
};

struct RenderOptions {
  bool shadows = false;         ///< shadow maps (about 3x the time with llvmpipe)
  bool reflections = false;     ///< reflective materials
  int multisamples = 0;         ///< MSAA samples of the offscreen buffer (0 = off)
  bool contact_forces = false;  ///< draw contact points and forces

  /// Throws std::invalid_argument ("RenderOptions.<field> = <value>: must be <rule>").
  void validate() const { param::int_at_least("RenderOptions", "multisamples", multisamples, 0); }
};

/// Thrown when no OSMesa context can be created (no software OpenGL on this machine).
class RenderContextError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Offscreen renderer of one model. Creates and owns an OSMesa context; render() makes it
/// current, so several renderers can live in one thread.
class OffscreenRenderer {
 public:
  /// `m` must outlive the renderer (only its rendering resources are copied to the GPU context).
  /// Throws RenderContextError when the OSMesa context cannot be created, std::invalid_argument
  /// for a non-positive size.
  OffscreenRenderer(const mjModel* m, int width, int height, const RenderOptions& options = {});
  ~OffscreenRenderer();
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

  /// Renders `d` (of the model given at construction) from a free camera. The image stays valid
  /// until the next render().
  const Image& render(mjData* d, const CameraView& view);
  /// Renders from a camera of the MJCF (e.g. the scene's "mcpc_overview"); throws
  /// std::invalid_argument for an unknown name.
  const Image& render(mjData* d, const std::string& camera);

  int width() const noexcept { return width_; }
  int height() const noexcept { return height_; }

 private:
  const Image& render_camera(mjData* d, const mjvCamera& camera);

  const mjModel* m_;
  int width_, height_;
  RenderOptions options_;
  osmesa_context* gl_ = nullptr;
  std::vector<unsigned char> gl_buffer_;  // OSMesa's default framebuffer (RGBA)
  mjvScene scene_;
  mjvOption option_;
  mjrContext context_;
  std::vector<unsigned char> raw_;  // bottom row first, as OpenGL reads it
  Image image_;
};

/// Writes an 8-bit RGB PNG (rows top to bottom). Throws std::runtime_error naming the path.
void write_png(const std::string& path, const unsigned char* rgb, int width, int height);
inline void write_png(const std::string& path, const Image& image) {
  write_png(path, image.rgb.data(), image.width, image.height);
}

/// Frames tiled left to right, top to bottom, `columns` per row, into one image.
class Filmstrip {
 public:
  /// Throws std::invalid_argument for columns < 1.
  explicit Filmstrip(int columns);
  /// Copies a frame; all frames must have the size of the first (std::invalid_argument).
  void add(const Image& frame);
  int size() const noexcept { return static_cast<int>(frames_.size()); }
  /// columns x ceil(size / columns) tiles (fewer columns if fewer frames); black where empty.
  Image compose() const;
  /// compose() written as PNG.
  void write_png(const std::string& path) const;

 private:
  int columns_;
  std::vector<Image> frames_;
};

/// Encodes frames to a video file with ffmpeg (H.264 / yuv420p MP4 when the path ends in .mp4),
/// through a pipe of raw RGB frames.
class VideoWriter {
 public:
  /// Starts ffmpeg. Throws std::runtime_error when ffmpeg is not on PATH (with the hint to
  /// install it) or cannot be started; std::invalid_argument for bad sizes or fps.
  VideoWriter(const std::string& path, int width, int height, double fps);
  ~VideoWriter();  ///< close() without throwing
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  /// Appends a frame of the size given at construction (std::invalid_argument otherwise,
  /// std::runtime_error when the pipe is broken).
  void write(const Image& frame);
  /// Finishes the file; throws std::runtime_error when ffmpeg failed. Idempotent.
  void close();
  int frames() const noexcept { return frames_; }

  /// True when an executable `ffmpeg` is on PATH.
  static bool ffmpeg_available();

 private:
  std::string path_;
  int width_, height_;
  std::unique_ptr<CommandPipe> pipe_;
  int frames_ = 0;
};

}  // namespace mcpc::sim
