#include "apps/stereocell/cmd_serve.h"

#include "stereocell/core/error.h"

#include "apps/stereocell/cli_common.h"
#include "apps/stereocell/viewer_server.h"
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <memory>

namespace stereocell::cli {
namespace {

struct ServeArgs {
  std::string dir;
  int port = 8080;
  std::string web_root = STEREOCELL_WEB_ROOT;
  CommonFlags common;
};

ViewerServer* g_server = nullptr;

extern "C" void StopServer(int) {
  if (g_server != nullptr) g_server->Stop();
}

void RunServe(const ServeArgs& args) {
  ApplyCommonFlags(args.common);
  namespace fs = std::filesystem;
  if (!fs::is_directory(args.dir)) {
    throw InvalidInput("'" + args.dir +
                       "': not a folder (give a run folder "
                       "of 'stereocell run' or 'stereocell demo')");
  }
  if (!fs::is_regular_file(fs::path(args.web_root) / "index.html")) {
    throw IoError("'" + args.web_root +
                  "': the viewer's page is not there (build the project, "
                  "or give --web-root)");
  }
  ViewerServer server(args.dir, args.web_root);
  const int port = server.Bind(args.port);
  g_server = &server;
  std::signal(SIGINT, StopServer);
  std::signal(SIGTERM, StopServer);
  std::printf("serving http://127.0.0.1:%d/ (run folder '%s'; Ctrl-C stops)\n",
              port,
              args.dir.c_str());
  std::fflush(stdout);
  server.Listen();
  g_server = nullptr;
}

}  // namespace

void SetupServe(CLI::App* app) {
  auto args = std::make_shared<ServeArgs>();
  CLI::App* cmd = app->add_subcommand(
      "serve",
      "The viewer of a run folder in the browser, on 127.0.0.1: images, "
      "disparity (recomputed from sliders), cloud, objects, cubes and "
      "the assembly played step by step");
  cmd->add_option("dir", args->dir, "Run folder ('stereocell run' or 'demo')")
      ->required();
  cmd->add_option("--port", args->port, "Port (0: any free one, printed)")
      ->capture_default_str()
      ->check(CLI::Range(0, 65535));
  cmd->add_option("--web-root", args->web_root, "The page's files")
      ->capture_default_str();
  AddCommonFlags(cmd, &args->common);
  cmd->callback([args] { RunServe(*args); });
}

}  // namespace stereocell::cli
