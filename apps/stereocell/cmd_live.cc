#include "apps/stereocell/cmd_live.h"

#include "stereocell/calib/pair_capture.h"
#include "stereocell/core/error.h"
#include "stereocell/io/file_util.h"
#include "stereocell/io/rig_file.h"
#include "stereocell/objects/table_tracker.h"
#include "stereocell/pipeline/live_cell.h"
#include "stereocell/rectify/rectification.h"
#include "stereocell/scene/stage_model.h"

#include <nlohmann/json.hpp>

#include "apps/stereocell/cli_common.h"
#include "apps/stereocell/stereo_input.h"
#include "apps/stereocell/viewer_server.h"
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <optional>
#include <signal.h>
#include <thread>

namespace stereocell::cli {
// Named: this file shares a unity translation unit with other commands.
namespace live_command {

using Clock = std::chrono::steady_clock;

std::atomic<bool> g_stop{false};
extern "C" void StopLive(int /*signal*/) { g_stop = true; }

struct LiveArgs {
  std::string left_glob, right_glob, rig;
  calib::PairSourceSpec source;
  double fps = 0;  // a recorded source played as a camera at this rate
  bool rectified = false;
  StageFlags stage;
  bool no_dense = false;
  MatcherFlags matcher;
  double table_moved_mm = objects::TableTrackOptions{}.moved_mm;
  scene::ChangeOptions changes;
  std::string robot_from_table;
  double clearance_mm = 10;
  std::string out = "live";
  int max_frames = 0;  // 0: every pair
  bool keep_scenes = false;
  int serve_port = -1;  // -1: no viewer
  std::string web_root = STEREOCELL_WEB_ROOT;
  CommonFlags common;
};

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto k = static_cast<std::size_t>(
      std::ceil(q * static_cast<double>(v.size())) - 1);
  return v[std::min(k, v.size() - 1)];
}

double MsSince(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

// One pair as read: its images (or why it could not be read), where it
// came from and when it was read (the latency counts from there).
struct Frame {
  int index = 0;
  cv::Mat left, right;
  std::string error;
  nlohmann::json source;
  std::string name;  // for messages
  Clock::time_point read_at;
  double read_ms = 0;
};

// A sequence of pairs: two globs of image files, or what calib::PairSource
// opens (two cameras, a side-by-side one, two videos or a side-by-side
// video).
class Source {
 public:
  Source(const LiveArgs& args, Clock::time_point start) : start_(start) {
    if (!args.left_glob.empty() || !args.right_glob.empty()) {
      if (args.left_glob.empty() || args.right_glob.empty()) {
        throw InvalidConfiguration(
            "--left and --right go together (two quoted globs)");
      }
      const calib::PairSourceSpec& p = args.source;
      if (p.left_device >= 0 || p.right_device >= 0 ||
          p.side_by_side_device >= 0 || !p.side_by_side_video.empty() ||
          !p.left_video.empty() || !p.right_video.empty()) {
        throw InvalidConfiguration(
            "one source at a time: --left and --right (images) or a "
            "camera or video flag, not both");
      }
      left_ = io::ExpandGlob(args.left_glob);
      right_ = io::ExpandGlob(args.right_glob);
      if (left_.size() != right_.size()) {
        throw InvalidInput("'" + args.left_glob + "' matches " +
                           std::to_string(left_.size()) + " files but '" +
                           args.right_glob + "' matches " +
                           std::to_string(right_.size()) +
                           ": left and right images must pair up one to one");
      }
      return;
    }
    std::string error;
    if (!args.source.Check(&error)) {
      const calib::PairSourceSpec& p = args.source;
      const bool some = p.left_device >= 0 || p.right_device >= 0 ||
                        p.side_by_side_device >= 0 ||
                        !p.side_by_side_video.empty() ||
                        !p.left_video.empty() || !p.right_video.empty();
      throw InvalidConfiguration(
          some ? error
               : "live needs one source: --left and --right (two quoted "
                 "globs), --left-video and --right-video, "
                 "--side-by-side-video, --left-device and --right-device, "
                 "or --side-by-side");
    }
    pairs_ = std::make_unique<calib::PairSource>(args.source);
  }
  bool is_camera() const { return pairs_ && pairs_->is_camera(); }
  // The files it reads (never to be written).
  std::vector<std::string> Files(const LiveArgs& args) const {
    std::vector<std::string> files = left_;
    files.insert(files.end(), right_.begin(), right_.end());
    for (const auto& f : {args.source.left_video,
                          args.source.right_video,
                          args.source.side_by_side_video}) {
      if (!f.empty()) files.push_back(f);
    }
    return files;
  }
  // The next pair; false at the end of the input (ended() says why, and
  // whether that is an error).
  bool Next(Frame* f) {
    const auto t0 = Clock::now();
    f->index = next_++;
    f->error.clear();
    if (!pairs_) {
      if (static_cast<std::size_t>(f->index) >= left_.size()) {
        ended_ = "the end of the image sequence";
        return false;
      }
      const std::string& l = left_[f->index];
      const std::string& r = right_[f->index];
      f->source = {l, r};
      f->name = l;
      try {
        StereoPair pair = ReadStereoPair(l, r, "", true);
        f->left = pair.left;
        f->right = pair.right;
      } catch (const Error& e) {
        // A broken file is that frame's error, not the end of the run.
        f->error = e.what();
      }
    } else {
      if (!pairs_->Next(&f->left, &f->right)) {
        ended_ = pairs_->ended();
        error_ = pairs_->error();
        return false;
      }
      if (pairs_->is_camera()) {
        f->source = {{"device_time_ms", MsSince(start_)}};
        f->name = pairs_->Describe() + " frame " + std::to_string(f->index);
      } else {
        f->source = {{"video_frame", f->index}};
        f->name = pairs_->Describe() + " frame " + std::to_string(f->index);
      }
    }
    f->read_at = Clock::now();
    f->read_ms = MsSince(t0);
    return true;
  }
  const std::string& ended() const { return ended_; }
  bool error() const { return error_; }

 private:
  Clock::time_point start_;
  std::vector<std::string> left_, right_;
  std::unique_ptr<calib::PairSource> pairs_;
  int next_ = 0;
  std::string ended_;
  bool error_ = false;
};

// The reader thread's hand-over: one frame, the newest. A frame not taken
// before the next one comes is dropped (a camera does not wait).
class Mailbox {
 public:
  void Put(Frame f) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (slot_) ++dropped_;
      slot_ = std::move(f);
    }
    changed_.notify_one();
  }
  void End() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ended_ = true;
    }
    changed_.notify_one();
  }
  // Waits for a frame; false at the end (or on a stop signal).
  bool Take(Frame* f) {
    std::unique_lock<std::mutex> lock(mutex_);
    while (!slot_ && !ended_ && !g_stop) {
      changed_.wait_for(lock, std::chrono::milliseconds(100));
    }
    if (!slot_) return false;
    *f = std::move(*slot_);
    slot_.reset();
    return true;
  }
  int dropped() {
    std::lock_guard<std::mutex> lock(mutex_);
    return dropped_;
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  std::optional<Frame> slot_;
  bool ended_ = false;
  int dropped_ = 0;
};

void RunLive(const LiveArgs& args) {
  ApplyCommonFlags(args.common);
  std::string why;
  if (!args.changes.Check(&why)) throw InvalidConfiguration(why);
  if (!(args.fps >= 0) || !(args.clearance_mm >= 0)) {
    throw InvalidConfiguration("--fps and --clearance-mm must be >= 0");
  }
  const auto start = Clock::now();
  Source source(args, start);
  // Outputs go through the checks every command's get (never one of the
  // inputs, a writable place), before any work.
  std::vector<std::string> inputs = source.Files(args);
  inputs.push_back(args.rig);
  if (!args.robot_from_table.empty()) inputs.push_back(args.robot_from_table);
  io::OutputSet outputs(inputs);
  if (!args.common.json_path.empty()) outputs.Add(args.common.json_path);
  namespace fs = std::filesystem;
  if (fs::exists(args.out) && !fs::is_directory(args.out)) {
    throw InvalidInput("'" + args.out + "': -o names a file, not a folder");
  }
  pipeline::LiveCellOptions cell_options;
  cell_options.rectified = args.rectified;
  cell_options.track.moved_mm = args.table_moved_mm;
  cell_options.changes = args.changes;
  cell_options.clearance_mm = args.clearance_mm;
  if (!args.robot_from_table.empty()) {
    cell_options.robot_from_table =
        scene::ReadRigidTransform(args.robot_from_table);
    cell_options.in_robot_frame = true;
  }
  StereoRig rig = io::ReadAnyRig(args.rig);
  if (!rig.has_rectification) rig = rectify::WithRectification({}, rig);
  cell_options.objects = StageOptionsFromFlags(args.stage, args.matcher, rig);
  cell_options.objects.dense = !args.no_dense;
  // Reused between frames: the rectification maps, the table plane (kept
  // while a check finds it in place, unless a table was given).
  pipeline::LiveCell cell(rig, cell_options);
  // The viewer first (a busy port fails before anything is written).
  std::unique_ptr<ViewerServer> server;
  int port = 0;
  if (args.serve_port >= 0) {
    if (!fs::is_regular_file(fs::path(args.web_root) / "index.html")) {
      throw IoError("'" + args.web_root +
                    "': the viewer's page is not there (build the project, "
                    "or give --web-root)");
    }
    server = std::make_unique<ViewerServer>(args.out, args.web_root);
    server->MarkLive();
    port = server->Bind(args.serve_port);
  }
  io::MakeDirectories(args.out);
  const std::string frames_path = args.out + "/frames.jsonl";
  const std::string scene_path = args.out + "/scene.json";
  const std::string pick_path = args.out + "/pick.json";
  // What an earlier run left: a robot must not take it for this one's.
  std::error_code ec;
  fs::remove(scene_path, ec);
  fs::remove(pick_path, ec);
  fs::remove_all(args.out + "/scenes", ec);
  if (args.keep_scenes) io::MakeDirectories(args.out + "/scenes");
  std::ofstream frames(frames_path, std::ios::trunc);
  if (!frames) throw IoError("'" + frames_path + "': cannot be written");
  bool wrote_scene = false;
  // Two threads where frames come at their own pace (a camera, or a
  // recording played at --fps): the reader's, which takes each frame as it
  // comes and hands over the newest, and this one, which works on it.
  // A recording played as fast as it can be is read here, frame by frame.
  // The guard stops and joins every thread however this function ends.
  const bool paced = source.is_camera() || args.fps > 0;
  Mailbox mailbox;
  std::exception_ptr reader_error;
  struct Threads {
    std::thread reader, server;
    ViewerServer* viewer = nullptr;
    struct sigaction previous_int {
    }, previous_term{};
    ~Threads() {
      g_stop = true;
      if (reader.joinable()) reader.join();
      if (viewer != nullptr) viewer->Stop();
      if (server.joinable()) server.join();
      sigaction(SIGINT, &previous_int, nullptr);
      sigaction(SIGTERM, &previous_term, nullptr);
    }
  } threads;
  g_stop = false;
  // A second Ctrl-C ends the process at once (a camera's read that hangs).
  struct sigaction stop {};
  stop.sa_handler = StopLive;
  stop.sa_flags = SA_RESETHAND;
  sigemptyset(&stop.sa_mask);
  sigaction(SIGINT, &stop, &threads.previous_int);
  sigaction(SIGTERM, &stop, &threads.previous_term);
  if (server) {
    threads.viewer = server.get();
    threads.server = std::thread([&server] { server->Listen(); });
    server->WaitUntilListening();
    std::printf("serving http://127.0.0.1:%d/ (live folder '%s')\n",
                port,
                args.out.c_str());
    std::fflush(stdout);
  }
  if (paced) {
    threads.reader = std::thread([&] {
      try {
        // A recording played at --fps: frame k is due k / fps after the
        // first is read.
        const auto first = Clock::now();
        Frame f;
        for (int k = 0; !g_stop; ++k) {
          if (args.fps > 0 && !source.is_camera()) {
            const auto due =
                first + std::chrono::duration_cast<Clock::duration>(
                            std::chrono::duration<double>(k / args.fps));
            while (!g_stop && Clock::now() < due) {
              std::this_thread::sleep_until(
                  std::min(due, Clock::now() + std::chrono::milliseconds(50)));
            }
            if (g_stop) break;
          }
          if (!source.Next(&f)) break;
          mailbox.Put(std::move(f));
          f = Frame();
        }
      } catch (...) {
        reader_error = std::current_exception();
      }
      mailbox.End();
    });
  }
  // JSON text of file names that are not UTF-8 is written with U+FFFD.
  const auto text = [](const nlohmann::json& j, int indent) {
    return j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
  };
  std::vector<double> latencies;
  int failed = 0;
  bool max_frames = false;
  for (int processed = 0; !g_stop; ++processed) {
    if (args.max_frames > 0 && processed >= args.max_frames) {
      max_frames = true;
      break;
    }
    Frame frame;
    if (!(paced ? mailbox.Take(&frame) : source.Next(&frame))) break;
    nlohmann::json line;
    if (!frame.error.empty()) {
      // A broken file is that frame's error, not the end of the run.
      line = {{"frame", frame.index},
              {"source", frame.source},
              {"status", "error"},
              {"error", frame.error},
              {"stages_ms", nlohmann::json::object()}};
      ++failed;
    } else {
      pipeline::LiveFrame done = cell.Process(
          frame.left, frame.right, frame.index, frame.source, frame.name);
      line = done.line;
      if (done.scene.is_null()) {
        ++failed;
      } else {
        try {
          const auto tw = Clock::now();
          done.picks["frame_index"] = frame.index;
          done.picks["source"] = frame.source;
          io::WriteFileAtomically(scene_path, text(done.scene, 2) + "\n");
          io::WriteFileAtomically(pick_path, text(done.picks, 2) + "\n");
          wrote_scene = true;
          if (args.keep_scenes) {
            char name[64];
            std::snprintf(name, sizeof name, "/scenes/%06d.json", frame.index);
            io::WriteFileAtomically(args.out + name,
                                    text(done.scene, 2) + "\n");
          }
          line["stages_ms"]["write"] = MsSince(tw);
        } catch (const Error& e) {
          ++failed;
          line["status"] = "error";
          line["error"] = e.what();
        }
      }
    }
    line["stages_ms"]["read"] = frame.read_ms;
    const double latency =
        std::chrono::duration<double, std::milli>(Clock::now() - frame.read_at)
            .count();
    line["latency_ms"] = latency;
    latencies.push_back(latency);
    frames << text(line, -1) << "\n" << std::flush;
    if (server) server->PublishFrame(line);
    if (!args.common.quiet) {
      std::fprintf(stderr,
                   "frame %d: %s, %zu objects, %zu changes, %.0f ms\n",
                   frame.index,
                   line["status"].get<std::string>().c_str(),
                   line.contains("objects") ? line["objects"].size() : 0,
                   line.contains("changes") ? line["changes"].size() : 0,
                   latency);
    }
  }
  const bool interrupted = g_stop.load();
  g_stop = true;  // the reader stops too
  if (threads.reader.joinable()) threads.reader.join();
  if (reader_error) std::rethrow_exception(reader_error);
  const int dropped = mailbox.dropped();
  const std::string ended = interrupted  ? std::string("interrupted")
                            : max_frames ? std::string("--max-frames reached")
                                         : source.ended();
  const nlohmann::json summary = {
      {"frames", latencies.size()},
      {"dropped", dropped},
      {"failed", failed},
      {"interrupted", interrupted},
      {"ended", ended},
      {"median_latency_ms", Percentile(latencies, 0.5)},
      {"p95_latency_ms", Percentile(latencies, 0.95)},
      {"frames_file", frames_path},
      {"scene_file", scene_path},
      {"pick_file", pick_path}};
  if (!args.common.json_path.empty()) {
    WriteJson(&outputs, args.common.json_path, summary);
  }
  CommitAndReport(&outputs);
  ReportWritten(frames_path);
  if (wrote_scene) {
    ReportWritten(scene_path);
    ReportWritten(pick_path);
  }
  char said[256];
  std::snprintf(said,
                sizeof(said),
                "%zu frames (%d failed, %d dropped), latency median %.0f ms, "
                "95th percentile %.0f ms",
                latencies.size(),
                failed,
                dropped,
                Percentile(latencies, 0.5),
                Percentile(latencies, 0.95));
  Say(args.common, said);
  // A camera that stopped, a video that ended before the other: what was
  // written stays (each line and scene.json whole), and the run says so.
  const bool stopped = !interrupted && !max_frames && source.error();
  if (server) {
    server->EndLive(summary);
    if (!interrupted) {
      if (stopped) std::fprintf(stderr, "%s\n", source.ended().c_str());
      Say(args.common, "still serving the last scene (Ctrl-C stops)");
      g_stop = false;
      while (!g_stop) {
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
    }
  }
  if (stopped) {
    throw IoError(source.ended() + "; the run ended there (" +
                  std::to_string(latencies.size()) + " frames in '" +
                  frames_path + "')");
  }
}

}  // namespace live_command

void SetupLive(CLI::App* app) {
  auto args = std::make_shared<live_command::LiveArgs>();
  CLI::App* cmd = app->add_subcommand(
      "live",
      "The objects on the table kept up to date over a sequence of pairs "
      "(image files, videos or cameras) -> frames.jsonl (one JSON line a "
      "frame, with what changed) and the latest scene.json and pick.json, "
      "rewritten atomically");
  cmd->add_option("--left",
                  args->left_glob,
                  "Left images, a quoted glob, sorted and paired in order");
  cmd->add_option("--right", args->right_glob, "Right images, a quoted glob");
  AddPairSourceFlags(cmd, &args->source);
  cmd->add_option("--fps",
                  args->fps,
                  "Play images or videos as a camera would, at this rate: "
                  "frames that come while one is worked on are dropped (0: "
                  "every frame, as fast as it goes)")
      ->capture_default_str();
  cmd->add_option("--rig",
                  args->rig,
                  "Rig: rig.yaml from 'stereocell calibrate' or a Middlebury "
                  "calib.txt")
      ->required();
  AddRectifiedFlag(cmd, &args->rectified);
  AddStageFlags(cmd, &args->stage);
  cmd->add_flag("--no-dense",
                args->no_dense,
                "Shape cue only: no dense matching, no table plane from the "
                "pair (needs --stage-distance-mm or --table)");
  AddMatcherFlags(cmd, &args->matcher);
  cmd->add_option("--table-moved-mm",
                  args->table_moved_mm,
                  "Fit the table plane afresh when a check puts it this far "
                  "from where it was (depth at an image corner)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--moved-mm",
                  args->changes.moved_mm,
                  "An object whose top centre moved farther is reported "
                  "moved")
      ->capture_default_str();
  cmd->add_option("--robot-from-table",
                  args->robot_from_table,
                  "4x4 rigid transform (16 numbers, row by row, text or "
                  "JSON): picks in the robot's base frame");
  cmd->add_option("--clearance-mm",
                  args->clearance_mm,
                  "Gripper clearance on each side of an object")
      ->capture_default_str();
  cmd->add_option("-o,--out", args->out, "Output folder")
      ->capture_default_str();
  cmd->add_option("--max-frames",
                  args->max_frames,
                  "Stop after this many frames (0: every pair)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--keep-scenes",
                args->keep_scenes,
                "Also every frame's scene as scenes/NNNNNN.json");
  cmd->add_option("--serve",
                  args->serve_port,
                  "Also serve the viewer on 127.0.0.1 at this port (0: any "
                  "free one, printed), following the scene frame by frame")
      ->check(CLI::Range(0, 65535));
  cmd->add_option("--web-root", args->web_root, "The page's files")
      ->capture_default_str();
  AddCommonFlags(cmd, &args->common);
  cmd->callback([args] { live_command::RunLive(*args); });
}

}  // namespace stereocell::cli
