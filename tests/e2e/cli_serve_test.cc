// `stereocell serve` end to end: the API's answers to good and bad
// requests (it keeps serving), and the page in Debian's chromium through
// playwright-core against a demo run.
#include "stereocell/io/file_util.h"

#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "tests/testing/cli_runner.h"
#include "tests/testing/testing.h"
#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

namespace stereocell {
namespace {

// `stereocell serve DIR --port 0` as a child process, stopped by SIGTERM.
class Server {
 public:
  explicit Server(const std::string& dir) {
    int out[2];
    if (pipe(out) != 0) return;
    pid_ = fork();
    if (pid_ == 0) {
      dup2(out[1], STDOUT_FILENO);
      close(out[0]);
      close(out[1]);
      const std::string cli = testing::CliPath();
      execl(cli.c_str(),
            cli.c_str(),
            "serve",
            dir.c_str(),
            "--port",
            "0",
            static_cast<char*>(nullptr));
      _exit(127);
    }
    close(out[1]);
    std::string line;
    char c = 0;
    while (read(out[0], &c, 1) == 1 && c != '\n') line += c;
    close(out[0]);
    std::smatch m;
    if (std::regex_search(line, m, std::regex(R"(127\.0\.0\.1:(\d+))"))) {
      port_ = std::stoi(m[1]);
    }
  }
  ~Server() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      int status = 0;
      waitpid(pid_, &status, 0);
    }
  }
  int port() const { return port_; }
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  int port_ = 0;
};

std::string ErrorOf(const httplib::Result& r) {
  return nlohmann::json::parse(r->body).at("error").get<std::string>();
}

TEST(CliServe, TheApiRejectsBadRequestsAndKeepsServing) {
  testing::TempDir dir;
  ASSERT_TRUE(testing::SynthRun(dir / "stage", dir / "run", 320, 240, 2));
  Server server(dir / "run");
  ASSERT_GT(server.port(), 0);
  httplib::Client client("127.0.0.1", server.port());
  client.set_read_timeout(60);

  auto run = client.Get("/api/run");
  ASSERT_TRUE(run);
  EXPECT_EQ(run->status, 200);
  const nlohmann::json info = nlohmann::json::parse(run->body);
  EXPECT_EQ(info.at("run").at("stages").size(), 8u);
  auto objects = client.Get("/api/files/objects.json");
  ASSERT_TRUE(objects);
  EXPECT_EQ(objects->status, 200);
  EXPECT_EQ(nlohmann::json::parse(objects->body),
            nlohmann::json::parse(io::ReadFile(dir / "run/objects.json")));
  EXPECT_EQ(client.Get("/api/files/no-such.json")->status, 404);

  // Out of the run folder, plain or encoded.
  for (const char* path : {"/api/files/../stage/rig.yaml",
                           "/api/files/%2e%2e/stage/rig.yaml",
                           "/api/files/..%2F..%2Fetc%2Fpasswd",
                           "/api/files/%2Fetc%2Fpasswd"}) {
    auto r = client.Get(path);
    ASSERT_TRUE(r) << path;
    EXPECT_EQ(r->status, 403) << path;
    EXPECT_NE(ErrorOf(r).find("outside the run folder"), std::string::npos);
  }
  struct Bad {
    std::string body;
    int status;
    std::string says;
  };
  const std::vector<Bad> bad = {
      {"{not json", 400, "not JSON"},
      {"[1, 2]", 400, "JSON object"},
      {R"({"num_disparities": 100000})", 422, "num_disparities"},
      {R"({"min_disparity": -9999})", 422, "min_disparity"},
      {R"({"settings": {"p9": 1}})", 422, "p9"},
      {R"({"settings": {"uniqueness": 7}})", 422, "uniqueness"},
      {R"({"matcher": "nonsense"})", 422, "nonsense"},
      {R"({"num_disparities": 320})", 422, "wider than the image"},
      {std::string(100 * 1024, ' '), 413, "64 KiB"},
      // Nested 20 000 deep: printing it in the error would overflow the
      // stack of the server's thread.
      {R"({"settings": )" + std::string(20000, '[') + std::string(20000, ']') +
           "}",
       400,
       "nests 20001 levels deep"},
  };
  for (const Bad& b : bad) {
    auto r = client.Post("/api/disparity", b.body, "application/json");
    ASSERT_TRUE(r) << b.says;
    EXPECT_EQ(r->status, b.status) << b.says << ": " << r->body;
    EXPECT_NE(r->body.find(b.says), std::string::npos) << r->body;
  }
  // Still serving; a good request recomputes the disparity.
  EXPECT_EQ(client.Get("/api/run")->status, 200);
  auto good = client.Post("/api/disparity",
                          R"({"num_disparities": 64, "settings": {"p2": 90}})",
                          "application/json");
  ASSERT_TRUE(good);
  ASSERT_EQ(good->status, 200) << good->body;
  EXPECT_EQ(good->get_header_value("Content-Type"), "image/png");
  const std::vector<uchar> png(good->body.begin(), good->body.end());
  const cv::Mat picture = cv::imdecode(png, cv::IMREAD_COLOR);
  EXPECT_EQ(picture.cols, 320);
  EXPECT_EQ(picture.rows, 240);
  EXPECT_GT(std::stod(good->get_header_value("X-Coverage-Pct")), 50);
}

// The resident memory of a process, kB (VmRSS).
long RssKb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string key;
  long value = -1;
  while (in >> key) {
    if (key == "VmRSS:") {
      in >> value;
      break;
    }
  }
  return value;
}

TEST(CliServe, SoakOf1000MixedRequestsFrom8Clients) {
  testing::TempDir dir;
  ASSERT_TRUE(testing::SynthRun(dir / "stage", dir / "run", 320, 240, 2));
  Server server(dir / "run");
  ASSERT_GT(server.port(), 0);
  const std::string objects = io::ReadFile(dir / "run/objects.json");
  std::atomic<int> good_ok{0}, bad_ok{0}, failed{0};
  // `per_client` requests from each of 8 clients at once, mixed: the run,
  // a file, a disparity, and a bad path, body and value.
  auto round = [&](int per_client) {
    std::vector<std::thread> clients;
    for (int t = 0; t < 8; ++t) {
      clients.emplace_back([&, t] {
        httplib::Client c("127.0.0.1", server.port());
        c.set_read_timeout(60);
        for (int i = 0; i < per_client; ++i) {
          const int kind = (t * per_client + i) % 6;
          const bool good = kind < 3;
          const int want = kind < 3    ? 200
                           : kind == 3 ? 403
                           : kind == 4 ? 400
                                       : 422;
          auto send = [&]() -> httplib::Result {
            switch (kind) {
              case 0:
                return c.Get("/api/run");
              case 1:
                return c.Get("/api/files/objects.json");
              case 2:
                return c.Post(
                    "/api/disparity",
                    R"({"num_disparities": 48, "settings": {"p2": 80}})",
                    "application/json");
              case 3:
                return c.Get("/api/files/%2e%2e/stage/rig.yaml");
              case 4:
                return c.Post("/api/disparity", "{oops", "application/json");
              default:
                return c.Post("/api/disparity",
                              R"({"num_disparities": 99999})",
                              "application/json");
            }
          };
          const httplib::Result r = send();
          if (!r || r->status != want) {
            ++failed;
          } else if (kind == 1 && r->body != objects) {
            ++failed;
          } else {
            ++(good ? good_ok : bad_ok);
          }
        }
      });
    }
    for (auto& c : clients) c.join();
  };
  // A warm-up round (the server's threads and the matcher's buffers
  // reach their size), then the soak.
  round(25);
  const long rss_before = RssKb(server.pid());
  good_ok = bad_ok = failed = 0;
  round(125);
  EXPECT_EQ(failed.load(), 0);
  EXPECT_EQ(good_ok.load() + bad_ok.load(), 1000);
  // Memory stays bounded: 1000 more requests (167 disparities) add at
  // most 32 MB to what the warm-up left. Under AddressSanitizer freed
  // memory waits in its quarantine (256 MB by default) before it is
  // reused, so there the resident size grows with the requests whether
  // anything leaks or not (33 MB measured once): the release build holds
  // the bound, the sanitizer build the quarantine on top.
#if defined(__SANITIZE_ADDRESS__)
  constexpr long kMaxGrowthKb = (32 + 256) * 1024;
#else
  constexpr long kMaxGrowthKb = 32 * 1024;
#endif
  const long rss_after = RssKb(server.pid());
  std::printf(
      "server memory: %ld kB after the warm-up, %ld kB after the "
      "soak\n",
      rss_before,
      rss_after);
  EXPECT_GT(rss_before, 0);
  EXPECT_LT(rss_after - rss_before, kMaxGrowthKb)
      << rss_before << " kB -> " << rss_after << " kB";
  httplib::Client c("127.0.0.1", server.port());
  EXPECT_EQ(c.Get("/api/run")->status, 200);  // still serving
}

TEST(CliServe, BadFolderGivesOneLine) {
  testing::TempDir dir;
  testing::ExpectRejected(
      "serve", {{{dir / "missing"}, 3, "missing"}}, {"--quiet"}, {});
}

TEST(CliServe, TheBrowserShowsTheDemoRun) {
  const std::string web = testing::SourceDir() + "/web";
  if (!std::filesystem::exists("/usr/bin/chromium") ||
      !std::filesystem::exists(web + "/node_modules/playwright-core")) {
    GTEST_SKIP() << "needs /usr/bin/chromium and playwright-core in "
                    "web/node_modules (make deps)";
  }
  testing::TempDir dir;
  ASSERT_EQ(
      testing::RunCli({"demo", "-o", dir / "demo", "--views", "6", "--quiet"})
          .exit_code,
      0);
  const auto browser = testing::RunProgram("node",
                                           {web + "/tests/viewer.mjs",
                                            testing::CliPath(),
                                            dir / "demo",
                                            dir / "viewer.png"});
  ASSERT_EQ(browser.exit_code, 0) << browser.out << browser.err;
  const nlohmann::json r = nlohmann::json::parse(browser.out);
  EXPECT_TRUE(r.at("errors").empty()) << r.dump();
  // The 3D view draws the table (1400 x 560 px canvas).
  EXPECT_GT(r.at("non_background_px").get<int>(), 20000) << r.dump();
  const nlohmann::json objects =
      nlohmann::json::parse(io::ReadFile(dir / "demo/objects.json"));
  EXPECT_EQ(r.at("objects_listed").get<std::size_t>(),
            objects.at("objects").size());
  EXPECT_GE(r.at("objects_listed").get<int>(), 1);
  EXPECT_TRUE(r.at("disparity_changed").get<bool>()) << r.dump();
  EXPECT_TRUE(std::filesystem::exists(dir / "viewer.png"));
}

}  // namespace
}  // namespace stereocell
