#include "tsattitude/camera/frame_source.h"
namespace tsattitude::camera {
Result<std::unique_ptr<FrameSource>> openReplaySource(const SourceConfig& config) {
  return makeError("replay " + config.device + ": not implemented yet");
}
}  // namespace tsattitude::camera
