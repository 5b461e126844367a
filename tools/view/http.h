// pitwall-view's HTTP side (cpp-httplib): the page's static files, the live
// stream as server-sent events, the replay as one JSON document and the
// human driver's input as POSTs.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "common/log.h"
#include "tools/view/drive.h"
#include "tools/view/sse.h"

namespace httplib {
class Server;
}

namespace pitwall::view {

struct HttpOptions {
  std::string host = "127.0.0.1";
  int port = 8080;  // 0: any free port
  std::string web_dir;
};

using InputHandler = std::function<bool(uint32_t kart, const DriveInput& input, std::string& error)>;

class ViewHttp {
 public:
  // `replay`: the replay document (replay mode) or empty (live: /api/stream).
  // Starts serving on its own thread; throws std::runtime_error when the
  // address cannot be bound or the web folder has no index.html.
  ViewHttp(const HttpOptions& options, SseHub& hub, std::string replay, InputHandler on_input);
  ~ViewHttp();
  ViewHttp(const ViewHttp&) = delete;
  ViewHttp& operator=(const ViewHttp&) = delete;
  int port() const { return port_; }
  std::string url() const;
  uint64_t bad_inputs() const { return bad_inputs_; }

 private:
  void routes();
  SseHub& hub_;
  std::string replay_;
  InputHandler on_input_;
  std::string host_;
  int port_ = 0;
  std::atomic<uint64_t> bad_inputs_{0};
  std::mutex bad_log_mutex_;
  RateLimit bad_log_;
  std::unique_ptr<httplib::Server> server_;
  std::thread thread_;
};

}  // namespace pitwall::view
