#include "apps/stereocell/viewer_server.h"

#include "stereocell/core/error.h"
#include "stereocell/io/file_util.h"
#include "stereocell/io/image_io.h"
#include "stereocell/io/json_file.h"
#include "stereocell/stereo/disparity.h"
#include "stereocell/stereo/matcher.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "apps/stereocell/viewer_api.h"
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>
#include <utility>

namespace stereocell::cli {
namespace {

namespace fs = std::filesystem;

constexpr std::size_t kMaxBody = std::size_t{64} * 1024;

void Fail(httplib::Response& res, int status, const std::string& message) {
  res.status = status;
  res.set_content(nlohmann::json{{"error", message}}.dump(),
                  "application/json");
}

std::string ContentType(const std::string& path) {
  const std::string ext = fs::path(path).extension().string();
  if (ext == ".json") return "application/json";
  if (ext == ".png") return "image/png";
  if (ext == ".ply" || ext == ".pfm") return "application/octet-stream";
  if (ext == ".yaml" || ext == ".xyz" || ext == ".obj" || ext == ".txt") {
    return "text/plain";
  }
  return "application/octet-stream";
}

}  // namespace

ViewerServer::ViewerServer(std::string run_dir, std::string web_root)
    : run_dir_(std::move(run_dir)), web_root_(std::move(web_root)) {
  Routes();
}

int ViewerServer::Bind(int port) {
  const int bound = port == 0
                        ? server_.bind_to_any_port("127.0.0.1")
                        : (server_.bind_to_port("127.0.0.1", port) ? port : -1);
  if (bound <= 0) {
    throw IoError("cannot listen on 127.0.0.1:" + std::to_string(port) +
                  " (in use?)");
  }
  return bound;
}

void ViewerServer::Listen() { server_.listen_after_bind(); }

void ViewerServer::WaitUntilListening() {
  for (int i = 0; i < 500 && !server_.is_running(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

void ViewerServer::Stop() {
  // No lock (a signal handler calls this): the live streams see the flag
  // within their wait's timeout.
  stopping_ = true;
  server_.stop();
}

void ViewerServer::MarkLive() {
  std::lock_guard<std::mutex> lock(live_mutex_);
  live_ = true;
}

void ViewerServer::PublishFrame(const nlohmann::json& line) {
  {
    std::lock_guard<std::mutex> lock(live_mutex_);
    live_ = true;
    live_events_.push_back(
        "event: frame\ndata: " +
        line.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) +
        "\n\n");
    // A camera running for days: the last kLiveKept lines are kept.
    constexpr std::size_t kLiveKept = 1000;
    if (live_events_.size() > kLiveKept) {
      live_events_.erase(live_events_.begin());
      ++live_dropped_;
    }
  }
  live_changed_.notify_all();
}

void ViewerServer::EndLive(const nlohmann::json& summary) {
  {
    std::lock_guard<std::mutex> lock(live_mutex_);
    live_ = true;
    live_ended_ = true;
    live_events_.push_back(
        "event: end\ndata: " +
        summary.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) +
        "\n\n");
  }
  live_changed_.notify_all();
}

void ViewerServer::LiveRoutes() {
  server_.Get(
      "/api/live", [this](const httplib::Request&, httplib::Response& res) {
        res.set_header("Cache-Control", "no-cache");
        // Each call sends the events the page has not had yet, waiting for the
        // next one (a comment every 15 s keeps the connection open); the stream
        // ends after the summary or when the server stops.
        // `sent`: how many events of the whole run this page has had (the
        // oldest may no longer be kept).
        auto sent = std::make_shared<std::size_t>(0);
        auto idle = std::make_shared<int>(0);
        res.set_chunked_content_provider(
            "text/event-stream",
            [this, sent, idle](std::size_t /*offset*/,
                               httplib::DataSink& sink) {
              std::unique_lock<std::mutex> lock(live_mutex_);
              const auto total = [&] {
                return live_dropped_ + live_events_.size();
              };
              const bool more =
                  live_changed_.wait_for(lock, std::chrono::seconds(1), [&] {
                    return stopping_ || *sent < total();
                  });
              if (stopping_) return false;
              std::string chunk;
              // A comment every 15 s of nothing keeps the connection open.
              if (!more && ++*idle % 15 == 0) chunk = ": waiting\n\n";
              *sent = std::max(*sent, live_dropped_);
              for (; *sent < total(); ++*sent) {
                chunk += live_events_[*sent - live_dropped_];
              }
              const bool ended = live_ended_;
              lock.unlock();
              // Nothing to send: call again (an empty chunk would end it).
              if (chunk.empty() && !ended) return true;
              if (!chunk.empty() && !sink.write(chunk.data(), chunk.size())) {
                return false;
              }
              if (ended) sink.done();
              return true;
            });
      });
}

void ViewerServer::Routes() {
  server_.set_payload_max_length(kMaxBody);
  server_.set_exception_handler([](const httplib::Request&,
                                   httplib::Response& res,
                                   std::exception_ptr e) {
    std::string what = "internal error";
    try {
      std::rethrow_exception(std::move(e));
    } catch (const std::exception& x) {
      what = x.what();
    } catch (...) {
    }
    Fail(res, 500, what);
  });
  // An oversized body never reaches a handler: httplib answers 413; the
  // error handler gives it our JSON body.
  server_.set_error_handler(
      [](const httplib::Request&, httplib::Response& res) {
        if (res.body.empty()) {
          const std::string m = res.status == 413 ? "the request body is over "
                                                    "64 KiB"
                                : res.status == 404 ? "no such page"
                                                    : "bad request";
          Fail(res, res.status, m);
        }
      });
  server_.set_mount_point("/", web_root_);
  LiveRoutes();

  server_.Get(
      "/api/run", [this](const httplib::Request&, httplib::Response& res) {
        nlohmann::json j;
        j["dir"] = run_dir_;
        const fs::path run = fs::path(run_dir_) / "run.json";
        j["run"] = nullptr;
        if (fs::exists(run)) {
          try {
            j["run"] = io::ReadJsonFile(run.string());
          } catch (const std::exception&) {
            j["run"] = nullptr;
          }
        }
        nlohmann::json files = nlohmann::json::array();
        std::error_code ec;
        for (auto it = fs::recursive_directory_iterator(run_dir_, ec);
             !ec && it != fs::recursive_directory_iterator();
             it.increment(ec)) {
          if (it->is_regular_file()) {
            files.push_back(fs::relative(it->path(), run_dir_).string());
          }
        }
        j["files"] = files;
        {
          std::lock_guard<std::mutex> lock(live_mutex_);
          j["live"] = live_;
        }
        stereo::MatcherSpec spec;
        j["matcher"] = stereo::MatcherSpecToJson(spec);
        j["matcher"]["settings"] = stereo::MatcherSettings(spec);
        res.set_content(j.dump(), "application/json");
      });

  server_.Get(
      R"(/api/files/(.+))",
      [this](const httplib::Request& req, httplib::Response& res) {
        const std::string path = InsideRunFolder(run_dir_, req.matches[1]);
        if (path.empty()) {
          Fail(res,
               403,
               "'" + req.matches[1].str() + "' is outside the run folder");
          return;
        }
        if (!fs::is_regular_file(path)) {
          Fail(res,
               404,
               "no file '" + req.matches[1].str() + "' in the run folder");
          return;
        }
        res.set_content(io::ReadFile(path), ContentType(path));
      });

  server_.Post(
      "/api/disparity",
      [this](const httplib::Request& req, httplib::Response& res) {
        stereo::MatcherSpec spec;
        std::string why;
        const int status = ParseDisparityRequest(req.body, &spec, &why);
        if (status != 200) {
          Fail(res, status, why);
          return;
        }
        std::lock_guard<std::mutex> lock(matcher_mutex_);
        if (left_.empty()) {
          const std::string l =
              InsideRunFolder(run_dir_, "rectified/left_rect.png");
          const std::string r =
              InsideRunFolder(run_dir_, "rectified/right_rect.png");
          if (l.empty() || r.empty() || !fs::exists(l) || !fs::exists(r)) {
            Fail(res,
                 404,
                 "the run folder has no rectified/left_rect.png and "
                 "right_rect.png to match");
            return;
          }
          left_ = io::ReadImage(l, io::ImageMode::kUnchanged);
          right_ = io::ReadImage(r, io::ImageMode::kUnchanged);
        }
        if (spec.range.min_disparity + spec.range.num_disparities >=
            left_.cols) {
          Fail(res, 422, "the disparity range is wider than the image");
          return;
        }
        cv::Mat confidence;
        cv::Mat d =
            stereo::MakeMatcher(spec)->Compute(left_, right_, &confidence);
        d.setTo(NAN, confidence == 0);
        const double shown =
            spec.range.min_disparity + spec.range.num_disparities;
        std::vector<uchar> png;
        cv::imencode(".png", stereo::ColourizeDisparity(d, shown), png);
        const double valid = cv::countNonZero(d == d);
        res.set_header(
            "X-Coverage-Pct",
            std::to_string(100.0 * valid / static_cast<double>(d.total())));
        res.set_content(std::string(png.begin(), png.end()), "image/png");
      });
}

}  // namespace stereocell::cli
