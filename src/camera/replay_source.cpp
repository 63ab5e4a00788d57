// The replay backend: a directory of frames (.pgm, .png, .tif/.tiff, read in file-name order) served as a camera
// at a chosen rate, looping or once. Every frame is decoded into memory at open (at most kMaxBytes), so serving
// allocates nothing; leases point into that memory. PGM is read here (8-bit, or 16-bit big-endian as Netpbm
// defines it, maxval giving the bit depth); PNG and TIFF through OpenCV's imgcodecs (8- or 16-bit grey only).
// All frames must share the first one's size and depth. Frame ids are the file indices; the device timestamp is
// index / rate (0 without a rate).
#include "tsattitude/camera/frame_source.h"

#include "tsattitude/base/file.h"

#include <opencv2/imgcodecs.hpp>

#include <time.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <memory>
#include <cctype>
#include <cstring>
#include <filesystem>
#include <vector>

namespace tsattitude::camera {
namespace {

constexpr std::size_t kMaxBytes = std::size_t{2} << 30;

struct Image {
  int width = 0;
  int height = 0;
  PixelFormat format = PixelFormat::kMono8;
  std::vector<std::uint8_t> pixels;  // rows of width · bytesPerPixel, 16-bit little-endian
};

PixelFormat formatForMaxValue(unsigned max_value) {
  if (max_value <= 255) return PixelFormat::kMono8;
  if (max_value <= 1023) return PixelFormat::kMono10;
  if (max_value <= 4095) return PixelFormat::kMono12;
  return PixelFormat::kMono16;
}

// Netpbm P5: "P5" whitespace width whitespace height whitespace maxval, one whitespace, then the raster.
Result<Image> readPgm(const std::string& path) {
  auto text = readFile(path);
  if (!text.ok()) return text.error();
  const std::string& d = *text;
  std::size_t pos = 0;
  auto skipSpaceAndComments = [&] {
    while (pos < d.size()) {
      if (d[pos] == '#') {
        while (pos < d.size() && d[pos] != '\n') ++pos;
      } else if (std::isspace(static_cast<unsigned char>(d[pos])) != 0) {
        ++pos;
      } else {
        break;
      }
    }
  };
  auto readNumber = [&](unsigned& out) {
    skipSpaceAndComments();
    const std::size_t start = pos;
    unsigned long value = 0;
    while (pos < d.size() && std::isdigit(static_cast<unsigned char>(d[pos])) != 0 && pos - start < 9) {
      value = value * 10 + static_cast<unsigned>(d[pos] - '0');
      ++pos;
    }
    out = static_cast<unsigned>(value);
    return pos > start;
  };
  if (d.size() < 2 || d[0] != 'P' || d[1] != '5') return makeError(path + ": not a binary PGM (P5)");
  pos = 2;
  unsigned width = 0, height = 0, max_value = 0;
  if (!readNumber(width) || !readNumber(height) || !readNumber(max_value) || pos >= d.size() ||
      std::isspace(static_cast<unsigned char>(d[pos])) == 0) {
    return makeError(path + ": bad PGM header");
  }
  ++pos;
  if (width == 0 || height == 0 || width > 65535 || height > 65535 || max_value == 0 || max_value > 65535) {
    return makeError(path + ": PGM size or maxval out of range");
  }
  Image image;
  image.width = static_cast<int>(width);
  image.height = static_cast<int>(height);
  image.format = formatForMaxValue(max_value);
  const std::size_t n = static_cast<std::size_t>(width) * height;
  const std::size_t bytes = n * (max_value > 255 ? 2 : 1);
  if (d.size() - pos < bytes) {
    return makeError(path + ": PGM raster has " + std::to_string(d.size() - pos) + " bytes, header says " +
                     std::to_string(bytes));
  }
  image.pixels.resize(bytes);
  if (max_value <= 255) {
    std::memcpy(image.pixels.data(), d.data() + pos, bytes);
  } else {
    for (std::size_t i = 0; i < n; ++i) {  // big-endian in the file, little-endian in a Frame
      image.pixels[2 * i] = static_cast<std::uint8_t>(d[pos + 2 * i + 1]);
      image.pixels[2 * i + 1] = static_cast<std::uint8_t>(d[pos + 2 * i]);
    }
  }
  return image;
}

Result<Image> readWithOpenCv(const std::string& path) {
  cv::Mat mat = cv::imread(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_GRAYSCALE);
  if (mat.empty()) return makeError(path + ": cannot decode the image");
  if (mat.depth() != CV_8U && mat.depth() != CV_16U) return makeError(path + ": neither 8- nor 16-bit grey");
  Image image;
  image.width = mat.cols;
  image.height = mat.rows;
  const bool wide = mat.depth() == CV_16U;
  image.format = wide ? PixelFormat::kMono16 : PixelFormat::kMono8;
  const std::size_t row_bytes = static_cast<std::size_t>(mat.cols) * (wide ? 2 : 1);
  image.pixels.resize(row_bytes * static_cast<std::size_t>(mat.rows));
  for (int v = 0; v < mat.rows; ++v) {
    const std::uint8_t* src = mat.ptr<std::uint8_t>(v);
    std::uint8_t* dst = image.pixels.data() + row_bytes * static_cast<std::size_t>(v);
    if (!wide) {
      std::memcpy(dst, src, row_bytes);
    } else {
      const auto* words = reinterpret_cast<const std::uint16_t*>(src);
      for (int u = 0; u < mat.cols; ++u) {
        dst[2 * u] = static_cast<std::uint8_t>(words[u] & 0xff);
        dst[2 * u + 1] = static_cast<std::uint8_t>(words[u] >> 8);
      }
    }
  }
  return image;
}

std::string lowerExtension(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

class ReplaySource final : public FrameSource {
 public:
  explicit ReplaySource(SourceConfig config) : config_(std::move(config)) {}

  Status load() {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (!fs::is_directory(config_.device, ec)) return makeError("replay " + config_.device + ": not a directory");
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(config_.device, ec)) {
      const std::string ext = lowerExtension(entry.path());
      if (entry.is_regular_file() && (ext == ".pgm" || ext == ".png" || ext == ".tif" || ext == ".tiff")) {
        files.push_back(entry.path());
      }
    }
    if (ec) return makeError("replay " + config_.device + ": " + ec.message());
    if (files.empty()) return makeError("replay " + config_.device + ": no .pgm, .png or .tif frames");
    std::sort(files.begin(), files.end());
    std::size_t total = 0;
    for (const auto& file : files) {
      auto image = lowerExtension(file) == ".pgm" ? readPgm(file.string()) : readWithOpenCv(file.string());
      if (!image.ok()) return makeError("replay: " + image.message());
      if (!images_.empty() && (image->width != images_[0].width || image->height != images_[0].height ||
                               image->format != images_[0].format)) {
        return makeError("replay: " + file.string() + ": " + std::to_string(image->width) + "x" +
                         std::to_string(image->height) + " " + std::string(pixelFormatName(image->format)) +
                         " differs from the first frame's " + std::to_string(images_[0].width) + "x" +
                         std::to_string(images_[0].height) + " " + std::string(pixelFormatName(images_[0].format)));
      }
      total += image->pixels.size();
      if (total > kMaxBytes) return makeError("replay " + config_.device + ": frames exceed 2 GiB");
      images_.push_back(std::move(*image));
    }
    format_.width = images_[0].width;
    format_.height = images_[0].height;
    format_.pixel_format = images_[0].format;
    format_.stride_bytes = static_cast<std::size_t>(format_.width) * bytesPerPixel(format_.pixel_format);
    slot_count_ = static_cast<std::size_t>(config_.buffer_count);
    slots_ = std::make_unique<Slot[]>(slot_count_);
    return {};
  }

  Status start() override {
    state_ = SourceState::kStreaming;
    next_index_ = 0;
    next_due_ns_ = monotonicNowNs();
    return {};
  }
  Status stop() override {
    state_ = SourceState::kStopped;
    return {};
  }

  Result<FrameLease> nextFrame(MonoNs timeout_ns) override {
    if (state_ == SourceState::kStopped) return makeError(describe() + ": not started");
    if (state_ == SourceState::kEnded) return FrameLease{};
    const MonoNs now = monotonicNowNs();
    if (config_.frame_rate_hz && next_due_ns_ > now) {
      if (next_due_ns_ - now > timeout_ns) {
        sleepUntil(now + timeout_ns);
        return FrameLease{};
      }
      sleepUntil(next_due_ns_);  // pacing to the replay rate
    }
    int slot = -1;
    for (std::size_t i = 0; i < slot_count_; ++i) {
      if (!slots_[i].leased) {
        slot = static_cast<int>(i);
        break;
      }
    }
    if (slot < 0) {
      ++underruns_;
      return FrameLease{};  // every pooled frame is held by the consumer
    }
    const Image& image = images_[next_index_ % images_.size()];
    Slot& s = slots_[static_cast<std::size_t>(slot)];
    s.leased = true;
    s.frame.data = image.pixels.data();
    s.frame.width = image.width;
    s.frame.height = image.height;
    s.frame.stride_bytes = format_.stride_bytes;
    s.frame.format = image.format;
    s.frame.sequence = delivered_++;
    s.frame.device_frame_id = next_index_;
    s.frame.device_timestamp_ns =
        config_.frame_rate_hz ? static_cast<std::int64_t>(static_cast<double>(next_index_) * 1e9 / *config_.frame_rate_hz)
                              : 0;
    s.frame.host_timestamp_ns = monotonicNowNs();
    ++next_index_;
    if (config_.frame_rate_hz) next_due_ns_ += static_cast<MonoNs>(1e9 / *config_.frame_rate_hz);
    if (next_index_ % images_.size() == 0 && !config_.replay_loop) state_ = SourceState::kEnded;
    return FrameLease(this, slot, &s.frame);
  }

  void releaseFrame(int slot) override { slots_[static_cast<std::size_t>(slot)].leased = false; }

  SourceState state() const override { return state_; }
  SourceFormat format() const override { return format_; }
  SourceStats stats() const override {
    SourceStats s;
    s.frames_delivered = delivered_;
    s.underruns = underruns_;
    return s;
  }
  std::string describe() const override {
    return "replay " + config_.device + " (" + std::to_string(images_.size()) + " frames)";
  }
  Status setFrameRateHz(double rate_hz) override {
    if (!(rate_hz > 0.0)) return makeError(describe() + ": rate must be positive");
    config_.frame_rate_hz = rate_hz;
    return {};
  }
  Result<double> frameRateHz() const override {
    if (!config_.frame_rate_hz) return makeError(describe() + ": unpaced (no rate set)");
    return *config_.frame_rate_hz;
  }

 private:
  struct Slot {
    std::atomic<bool> leased{false};
    Frame frame;
  };

  static void sleepUntil(MonoNs t) {
    timespec ts{static_cast<time_t>(t / 1'000'000'000), static_cast<long>(t % 1'000'000'000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
  }

  SourceConfig config_;
  std::vector<Image> images_;
  std::unique_ptr<Slot[]> slots_;
  std::size_t slot_count_ = 0;
  SourceFormat format_;
  SourceState state_ = SourceState::kStopped;
  std::uint64_t next_index_ = 0;
  MonoNs next_due_ns_ = 0;
  std::uint64_t delivered_ = 0;
  std::uint64_t underruns_ = 0;
};

}  // namespace

Result<std::unique_ptr<FrameSource>> openReplaySource(const SourceConfig& config) {
  auto source = std::make_unique<ReplaySource>(config);
  if (Status s = source->load(); !s) return s.error();
  return std::unique_ptr<FrameSource>(std::move(source));
}

}  // namespace tsattitude::camera
