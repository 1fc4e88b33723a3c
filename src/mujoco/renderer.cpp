// Headless rendering (mcpc/mujoco/renderer.hpp): OSMesa + MuJoCo's offscreen buffer, libpng,
// ffmpeg through a pipe.
#include "mcpc/mujoco/renderer.hpp"

#include <GL/osmesa.h>
#include <png.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace mcpc::sim {

OffscreenRenderer::OffscreenRenderer(const mjModel* m, int width, int height,
                                     const RenderOptions& options)
    : m_(m), width_(width), height_(height), options_(options) {
  if (!m) throw std::invalid_argument("OffscreenRenderer: model is null");
  if (width <= 0 || height <= 0) {
    throw std::invalid_argument("OffscreenRenderer: size " + std::to_string(width) + " x " +
                                std::to_string(height) + " must be positive");
  }
  options.validate();
  gl_ = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
  if (!gl_) {
    throw RenderContextError(
        "OffscreenRenderer: OSMesaCreateContextExt failed (software OpenGL unavailable)");
  }
  gl_buffer_.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 4);
  if (!OSMesaMakeCurrent(gl_, gl_buffer_.data(), GL_UNSIGNED_BYTE, width, height)) {
    OSMesaDestroyContext(gl_);
    throw RenderContextError("OffscreenRenderer: OSMesaMakeCurrent failed");
  }
  mjv_defaultScene(&scene_);
  mjv_defaultOption(&option_);
  mjr_defaultContext(&context_);
  // The offscreen buffer's size and samples come from the model's visual options: set them on a
  // copy (the caller's model stays const), which only lives while the context is made.
  mjModel* copy = mj_copyModel(nullptr, m);
  copy->vis.global.offwidth = width;
  copy->vis.global.offheight = height;
  copy->vis.quality.offsamples = options.multisamples;
  mjv_makeScene(m, &scene_, 10000);
  mjr_makeContext(copy, &context_, mjFONTSCALE_100);
  mj_deleteModel(copy);
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  if (context_.currentBuffer != mjFB_OFFSCREEN) {
    mjr_freeContext(&context_);
    mjv_freeScene(&scene_);
    OSMesaDestroyContext(gl_);
    throw std::runtime_error("OffscreenRenderer: MuJoCo's offscreen buffer is not available");
  }
  if (options.contact_forces) {
    option_.flags[mjVIS_CONTACTPOINT] = 1;
    option_.flags[mjVIS_CONTACTFORCE] = 1;
  }
  raw_.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3);
  image_.width = width;
  image_.height = height;
  image_.rgb.resize(raw_.size());
}

OffscreenRenderer::~OffscreenRenderer() {
  OSMesaMakeCurrent(gl_, gl_buffer_.data(), GL_UNSIGNED_BYTE, width_, height_);
  mjr_freeContext(&context_);
  mjv_freeScene(&scene_);
  OSMesaDestroyContext(gl_);
}

const Image& OffscreenRenderer::render(mjData* d, const CameraView& view) {
  mjvCamera camera;
  mjv_defaultCamera(&camera);
  camera.type = mjCAMERA_FREE;
  for (int k = 0; k < 3; ++k)
    camera.lookat[k] = view.lookat(k);
  camera.distance = view.distance;
  camera.azimuth = view.azimuth;
  camera.elevation = view.elevation;
  return render_camera(d, camera);
}

const Image& OffscreenRenderer::render(mjData* d, const std::string& name) {
  const int id = mj_name2id(m_, mjOBJ_CAMERA, name.c_str());
  if (id < 0) throw std::invalid_argument("OffscreenRenderer: no camera '" + name + "'");
  mjvCamera camera;
  mjv_defaultCamera(&camera);
  camera.type = mjCAMERA_FIXED;
  camera.fixedcamid = id;
  return render_camera(d, camera);
}

const Image& OffscreenRenderer::render_camera(mjData* d, const mjvCamera& camera) {
  OSMesaMakeCurrent(gl_, gl_buffer_.data(), GL_UNSIGNED_BYTE, width_, height_);
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  mjvCamera cam = camera;
  mjv_updateScene(m_, d, &option_, nullptr, &cam, mjCAT_ALL, &scene_);
  scene_.flags[mjRND_SHADOW] = options_.shadows ? 1 : 0;
  scene_.flags[mjRND_REFLECTION] = options_.reflections ? 1 : 0;
  const mjrRect viewport = {0, 0, width_, height_};
  mjr_render(viewport, &scene_, &context_);
  mjr_readPixels(raw_.data(), nullptr, viewport, &context_);
  const std::size_t row = static_cast<std::size_t>(width_) * 3;
  for (int y = 0; y < height_; ++y) {  // OpenGL's rows run bottom to top
    std::memcpy(image_.rgb.data() + static_cast<std::size_t>(y) * row,
                raw_.data() + static_cast<std::size_t>(height_ - 1 - y) * row, row);
  }
  return image_;
}

void write_png(const std::string& path, const unsigned char* rgb, int width, int height) {
  if (!rgb || width <= 0 || height <= 0) {
    throw std::invalid_argument("write_png: empty image for " + path);
  }
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (!file)
    throw std::runtime_error("write_png: cannot open " + path + ": " + std::strerror(errno));
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_write_struct(&png, &info);
    std::fclose(file);
    throw std::runtime_error("write_png: libpng initialisation failed for " + path);
  }
  // libpng reports errors by longjmp: nothing with a destructor is created below this point.
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    std::fclose(file);
    throw std::runtime_error("write_png: libpng failed writing " + path);
  }
  png_init_io(png, file);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8,
               PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, 3);
  png_write_info(png, info);
  for (int y = 0; y < height; ++y) {
    png_write_row(png, rgb + static_cast<std::size_t>(y) * static_cast<std::size_t>(width) * 3);
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  if (std::fclose(file) != 0) throw std::runtime_error("write_png: cannot close " + path);
}

Filmstrip::Filmstrip(int columns) : columns_(columns) {
  if (columns < 1) {
    throw std::invalid_argument("Filmstrip: columns = " + std::to_string(columns) +
                                " must be >= 1");
  }
}

void Filmstrip::add(const Image& frame) {
  if (frame.width <= 0 || frame.height <= 0 ||
      frame.rgb.size() != static_cast<std::size_t>(frame.width) * frame.height * 3) {
    throw std::invalid_argument("Filmstrip::add: malformed frame");
  }
  if (!frames_.empty() &&
      (frame.width != frames_.front().width || frame.height != frames_.front().height)) {
    throw std::invalid_argument("Filmstrip::add: frame is " + std::to_string(frame.width) + " x " +
                                std::to_string(frame.height) + ", the first was " +
                                std::to_string(frames_.front().width) + " x " +
                                std::to_string(frames_.front().height));
  }
  frames_.push_back(frame);
}

Image Filmstrip::compose() const {
  Image out;
  if (frames_.empty()) return out;
  const int n = static_cast<int>(frames_.size());
  const int cols = std::min(columns_, n);
  const int rows = (n + cols - 1) / cols;
  const int w = frames_.front().width, h = frames_.front().height;
  out.width = cols * w;
  out.height = rows * h;
  out.rgb.assign(static_cast<std::size_t>(out.width) * out.height * 3, 0);
  const std::size_t row = static_cast<std::size_t>(w) * 3;
  for (int i = 0; i < n; ++i) {
    const int tx = i % cols, ty = i / cols;
    for (int y = 0; y < h; ++y) {
      std::memcpy(
          out.rgb.data() + (static_cast<std::size_t>(ty * h + y) * out.width + tx * w) * 3,
          frames_[static_cast<std::size_t>(i)].rgb.data() + static_cast<std::size_t>(y) * row, row);
    }
  }
  return out;
}

void Filmstrip::write_png(const std::string& path) const {
  if (frames_.empty()) throw std::invalid_argument("Filmstrip::write_png: no frames for " + path);
  sim::write_png(path, compose());
}

bool VideoWriter::ffmpeg_available() {
  const char* path = std::getenv("PATH");
  if (!path) return false;
  std::string dirs(path);
  std::size_t start = 0;
  while (start <= dirs.size()) {
    const std::size_t end = std::min(dirs.find(':', start), dirs.size());
    const std::string dir = end > start ? dirs.substr(start, end - start) : ".";
    if (access((dir + "/ffmpeg").c_str(), X_OK) == 0) return true;
    start = end + 1;
  }
  return false;
}

VideoWriter::VideoWriter(const std::string& path, int width, int height, double fps)
    : path_(path), width_(width), height_(height) {
  if (width <= 0 || height <= 0 || !std::isfinite(fps) || fps <= 0.0) {
    throw std::invalid_argument("VideoWriter: size " + std::to_string(width) + " x " +
                                std::to_string(height) + " and fps " + std::to_string(fps) +
                                " must be positive");
  }
  if (!ffmpeg_available()) {
    throw std::runtime_error(
        "VideoWriter: ffmpeg not found on PATH (Debian: apt-get install "
        "ffmpeg); cannot write " +
        path);
  }
  char fps_text[32];
  std::snprintf(fps_text, sizeof(fps_text), "%.6g", fps);
  // No shell: the path reaches ffmpeg as one argument whatever it contains, and through the file:
  // protocol, so a path like "-x" or "pipe:1" is a file name, not an option or a protocol. yuv420p
  // needs even sizes: pad by one pixel when odd.
  pipe_ = std::make_unique<CommandPipe>(
      std::vector<std::string>{"ffmpeg",
                               "-hide_banner",
                               "-loglevel",
                               "error",
                               "-y",
                               "-f",
                               "rawvideo",
                               "-pixel_format",
                               "rgb24",
                               "-video_size",
                               std::to_string(width) + "x" + std::to_string(height),
                               "-framerate",
                               fps_text,
                               "-i",
                               "-",
                               "-vf",
                               "pad=ceil(iw/2)*2:ceil(ih/2)*2",
                               "-pix_fmt",
                               "yuv420p",
                               "file:" + path});
}

VideoWriter::~VideoWriter() {
  try {
    close();
  } catch (const std::exception&) {  // destructors do not throw; call close() to see errors
  }
}

void VideoWriter::write(const Image& frame) {
  if (!pipe_) throw std::runtime_error("VideoWriter::write: " + path_ + " is closed");
  if (frame.width != width_ || frame.height != height_ ||
      frame.rgb.size() != static_cast<std::size_t>(width_) * height_ * 3) {
    throw std::invalid_argument("VideoWriter::write: frame is " + std::to_string(frame.width) +
                                " x " + std::to_string(frame.height) + ", the video " +
                                std::to_string(width_) + " x " + std::to_string(height_));
  }
  if (!pipe_->write(frame.rgb.data(), frame.rgb.size())) {
    throw std::runtime_error("VideoWriter::write: ffmpeg stopped reading (" + path_ + ")");
  }
  ++frames_;
}

void VideoWriter::close() {
  if (!pipe_) return;
  const int status = pipe_->close();
  pipe_.reset();
  if (status != 0) {
    throw std::runtime_error("VideoWriter: ffmpeg failed (status " + std::to_string(status) +
                             ") writing " + path_);
  }
}

}  // namespace mcpc::sim
