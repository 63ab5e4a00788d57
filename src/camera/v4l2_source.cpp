#include "tsattitude/camera/frame_source.h"
namespace tsattitude::camera {
Result<std::unique_ptr<FrameSource>> openV4l2Source(const SourceConfig& config) {
  return makeError("v4l2 camera " + config.device + ": not implemented yet");
}
}  // namespace tsattitude::camera
