// The local viewer's server: one page (web/) and a small JSON API over a
// run folder (what `stereocell run` or `stereocell demo` wrote), bound to
// 127.0.0.1 only.
//
//   GET  /                      the page; its scripts and the vendored
//                               three.js under /vendor/
//   GET  /api/run               run.json, the files of the folder, the
//                               matcher's settings and their ranges
//   GET  /api/files/<path>      a file of the run folder (no way out of it)
//   GET  /api/live              the live cell (`stereocell live --serve`):
//                               server-sent events, one `frame` event a
//                               frame (its frames.jsonl line), the last
//                               1000 lines first to a page that joins late,
//                               and an `end` event with the summary
//   POST /api/disparity         {"matcher", "min_disparity",
//                               "num_disparities", "settings": {...}}:
//                               the disparity of the run's rectified pair
//                               recomputed, as a colour PNG
//
// Bad requests get a 4xx and {"error": "..."}: malformed JSON (400), a
// value out of range or an unknown setting (422), a path outside the run
// folder (403), a body over 64 KiB (413); the server keeps serving.
#pragma once

#include <httplib.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace stereocell::cli {

class ViewerServer {
 public:
  // `run_dir`: the folder to serve; `web_root`: the page's files.
  ViewerServer(std::string run_dir, std::string web_root);
  // Binds 127.0.0.1:port (0: a free port); returns the port, or throws
  // IoError.
  int Bind(int port);
  // Serves until Stop() (from another thread or a signal handler).
  void Listen();
  // Waits (up to 5 s) until Listen serves: a Stop before that is lost.
  void WaitUntilListening();
  // Safe from a signal handler: sets a flag and stops the listener.
  void Stop();

  // The live cell: `line` (one frame's frames.jsonl line) to every page
  // following /api/live; EndLive sends the summary and ends the streams.
  // Thread-safe; /api/run says "live": true once either was called.
  void MarkLive();  // before the first frame: the page follows /api/live
  void PublishFrame(const nlohmann::json& line);
  void EndLive(const nlohmann::json& summary);

 private:
  void Routes();
  void LiveRoutes();
  // What /api/live has sent so far, in order (events as SSE text).
  std::mutex live_mutex_;
  std::condition_variable live_changed_;
  std::vector<std::string> live_events_;
  bool live_ = false, live_ended_ = false;
  std::atomic<bool> stopping_{false};
  std::size_t live_dropped_ = 0;  // events no longer kept (the oldest)
  std::string run_dir_;
  std::string web_root_;
  httplib::Server server_;
  std::mutex matcher_mutex_;  // one recomputation at a time
  cv::Mat left_, right_;      // the rectified pair, read on first use
  double max_shown_disparity_ = 0;
};

}  // namespace stereocell::cli
