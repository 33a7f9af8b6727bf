#include "sail/server/world_runner.h"

#include <cstdio>

#include "sail/common/check.h"
#include "sail/protocol/ros_layout.h"
#include "sail/protocol/topics.h"

namespace sail::server {
namespace {

using protocol::Qos;

// The world's topics on Cyclone DDS, named and with the QoS docs/dds.md gives.
class DdsWorldTopics final : public WorldTopics {
 public:
  DdsWorldTopics(const protocol::Participant& p, const worlds::WorldSpec& spec,
                 const RunnerConfig& config)
      : description_(p, protocol::topics::WorldDescription(spec.name), Qos::kLatched),
        clock_(p, protocol::topics::Clock(spec.name), Qos::kSensor),
        objects_(p, protocol::topics::ObjectStates(spec.name), Qos::kSensor),
        status_(p, protocol::topics::EpisodeStatus(spec.name), Qos::kLatched),
        control_(p, protocol::topics::EpisodeControl(spec.name), Qos::kReliable),
        input_(p) {
    if (config.ros_clock)
      ros_clock_ = std::make_unique<protocol::Publisher<protocol::RosClockMsg>>(
          p, protocol::topics::RosClock(), Qos::kSensor);
    for (const worlds::RobotSpec& robot : spec.robots) {
      Robot r;
      r.state = std::make_unique<protocol::Publisher<protocol::RobotStateMsg>>(
          p, protocol::topics::RobotState(spec.name, robot.name), Qos::kSensor);
      r.command = std::make_unique<protocol::Subscriber<protocol::JointCommandMsg>>(
          p, protocol::topics::JointCommand(spec.name, robot.name), Qos::kReliable);
      input_.Attach(*r.command);
      robots_.push_back(std::move(r));
    }
    input_.Attach(control_);
    if (!config.render) return;
    for (const worlds::CameraSpec& camera : spec.cameras) {
      Camera c;
      c.image = std::make_unique<protocol::Publisher<protocol::ImageMsg>>(
          p, protocol::topics::Image(spec.name, camera.name), Qos::kSensor);
      if (protocol::StreamsImageChunks(camera.width_px, camera.height_px))
        c.chunk = std::make_unique<ChunkPublisher>(
            p, protocol::topics::ImageChunk(spec.name, camera.name), Qos::kSensor);
      c.info = std::make_unique<protocol::Publisher<protocol::CameraInfoMsg>>(
          p, protocol::topics::CameraInfo(spec.name, camera.name), Qos::kSensor);
      c.ros_frame_id = spec.name + "/" + camera.name;
      if (config.ros_images && config.image_encoding == ImageEncoding::kRgb8)
        c.ros_colour =
            std::make_unique<RosStream>(p, protocol::topics::RosImage(spec.name, camera.name),
                                        protocol::topics::RosCameraInfo(spec.name, camera.name));
      if (config.publish_depth)
        c.depth = std::make_unique<protocol::Publisher<protocol::ImageMsg>>(
            p, protocol::topics::Depth(spec.name, camera.name), Qos::kSensor);
      if (config.publish_depth && config.ros_images)
        c.ros_depth = std::make_unique<RosStream>(
            p, protocol::topics::RosDepthImage(spec.name, camera.name),
            protocol::topics::RosDepthCameraInfo(spec.name, camera.name));
      cameras_.push_back(std::move(c));
    }
  }

  void PublishDescription(const protocol::WorldDescriptionMsg& m) override {
    description_.Publish(m);
  }
  void PublishClock(const protocol::ClockMsg& m) override {
    clock_.Publish(m);
    if (ros_clock_) ros_clock_->Publish(protocol::ToRosClock(m));
  }
  void PublishObjects(const protocol::ObjectStatesMsg& m) override { objects_.Publish(m); }
  void PublishStatus(const protocol::EpisodeStatusMsg& m) override { status_.Publish(m); }
  void PublishRobotState(int robot, const protocol::RobotStateMsg& m) override {
    robots_.at(static_cast<size_t>(robot)).state->Publish(m);
  }
  void PublishFrame(int camera, const protocol::ImageMsg& image, const protocol::ImageMsg* depth,
                    const protocol::CameraInfoMsg& info) override {
    Camera& c = cameras_.at(static_cast<size_t>(camera));
    // Each form of the frame only when it has readers: writing one that
    // nobody reads still costs a copy of its pixels.
    if (c.image->matched() > 0) c.image->Publish(image);
    if (c.chunk && c.chunk->matched() > 0) PublishChunk(&c, image);
    if (depth && c.depth) c.depth->Publish(*depth);
    c.info->Publish(info);
    if (!c.ros_colour && !c.ros_depth) return;
    // Colour and depth are rendered from the same optical frame: one
    // camera_info serves both.
    const protocol::RosCameraInfoMsg ros_info = protocol::ToRosCameraInfo(info, c.ros_frame_id);
    if (c.ros_colour) c.ros_colour->Publish(protocol::ToRosImage(image, c.ros_frame_id), ros_info);
    if (depth && c.ros_depth)
      c.ros_depth->Publish(protocol::ToRosDepthImage(*depth, info.far_m, c.ros_frame_id), ros_info);
  }
  void TakeControl(std::vector<protocol::EpisodeControlMsg>* out) override { control_.Take(out); }
  void TakeCommands(int robot, std::vector<ReceivedCommand>* out) override {
    commands_.clear();
    writers_.clear();
    robots_.at(static_cast<size_t>(robot)).command->Take(&commands_, &writers_);
    for (size_t i = 0; i < commands_.size(); ++i)
      out->push_back({std::move(commands_[i]), writers_[i]});
  }
  void WaitForInput(double timeout_s) override { input_.Wait(timeout_s); }
  void WaitForControl(double timeout_s) override { control_.Wait(timeout_s); }

 private:
  struct Robot {
    std::unique_ptr<protocol::Publisher<protocol::RobotStateMsg>> state;
    std::unique_ptr<protocol::Subscriber<protocol::JointCommandMsg>> command;
  };
  // A ROS camera stream (--ros): an image topic and the camera_info beside it.
  struct RosStream {
    RosStream(const protocol::Participant& p, const std::string& image_topic,
              const std::string& info_topic)
        : image(p, image_topic, Qos::kSensor), info(p, info_topic, Qos::kSensor) {}
    void Publish(const protocol::RosImageMsg& m, const protocol::RosCameraInfoMsg& i) {
      image.Publish(m);
      info.Publish(i);
    }
    protocol::Publisher<protocol::RosImageMsg> image;
    protocol::Publisher<protocol::RosCameraInfoMsg> info;
  };
  using ChunkPublisher = protocol::Publisher<protocol::ImageMsg, protocol::ImageChunkWire>;
  struct Camera {
    std::unique_ptr<protocol::Publisher<protocol::ImageMsg>> image, depth;
    std::unique_ptr<ChunkPublisher> chunk;  // cameras up to 640x480
    bool chunk_failed = false;              // said once
    std::unique_ptr<protocol::Publisher<protocol::CameraInfoMsg>> info;
    std::unique_ptr<RosStream> ros_colour, ros_depth;  // rgb8 frames only; with publish_depth
    std::string ros_frame_id;
  };
  // A frame the chunk cannot take (a compressed frame over its bytes, no
  // shared-memory chunk left to loan) is missed by the chunk's readers, said
  // once per camera; the server goes on serving.
  static void PublishChunk(Camera* c, const protocol::ImageMsg& image) {
    try {
      c->chunk->Publish(image);
    } catch (const Error& e) {
      if (!c->chunk_failed)
        std::fprintf(stderr, "sail server: camera '%s': frames missed on image_chunk: %s\n",
                     image.camera.c_str(), e.what());
      c->chunk_failed = true;
    }
  }
  protocol::Publisher<protocol::WorldDescriptionMsg> description_;
  protocol::Publisher<protocol::ClockMsg> clock_;
  std::unique_ptr<protocol::Publisher<protocol::RosClockMsg>> ros_clock_;  // --ros
  protocol::Publisher<protocol::ObjectStatesMsg> objects_;
  protocol::Publisher<protocol::EpisodeStatusMsg> status_;
  protocol::Subscriber<protocol::EpisodeControlMsg> control_;
  protocol::WaitSet input_;  // every command topic and episode control
  std::vector<Robot> robots_;
  std::vector<protocol::JointCommandMsg> commands_;  // TakeCommands', reused
  std::vector<uint64_t> writers_;
  std::vector<Camera> cameras_;
};

}  // namespace

WorldRunner::WorldRunner(worlds::WorldSpec spec, const protocol::Participant& participant,
                         const RunnerConfig& config)
    : name_(spec.name) {
  topics_ = std::make_unique<DdsWorldTopics>(participant, spec, config);
  served_ =
      std::make_unique<ServedWorld>(std::move(spec), config, topics_.get(), &stats_, &round_trips_);
}

WorldRunner::~WorldRunner() { Stop(); }

void WorldRunner::Stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void WorldRunner::RecordRoundTrips(size_t capacity) {
  SAIL_THROW_UNLESS(!thread_.joinable(), "RecordRoundTrips must be called before Start");
  round_trips_.capacity = capacity;
  round_trips_.samples_us.clear();
  round_trips_.samples_us.reserve(capacity);
}

void WorldRunner::Start() {
  SAIL_THROW_UNLESS(!thread_.joinable(), "world '" << name() << "' is already running");
  stop_ = false;
  thread_ = std::thread([this] {
    served_->Begin();
    while (!stop_) served_->Tick(stop_);
    served_->End();
  });
}

}  // namespace sail::server
