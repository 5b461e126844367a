#include "tools/view/http.h"

#include <httplib.h>
#include <spdlog/spdlog.h>

#include <charconv>
#include <filesystem>
#include <map>
#include <stdexcept>

namespace pitwall::view {
namespace {

std::multimap<std::string, std::string> params_of(const httplib::Request& req) {
  return {req.params.begin(), req.params.end()};
}

}  // namespace

ViewHttp::ViewHttp(const HttpOptions& options, SseHub& hub, std::string replay, InputHandler on_input)
    : hub_(hub),
      replay_(std::move(replay)),
      on_input_(std::move(on_input)),
      host_(options.host),
      server_(std::make_unique<httplib::Server>()) {
  if (!std::filesystem::exists(options.web_dir + "/index.html"))
    throw std::runtime_error("no page in '" + options.web_dir + "' (index.html missing; --web DIR)");
  if (!server_->set_mount_point("/", options.web_dir))
    throw std::runtime_error("cannot serve '" + options.web_dir + "'");
  routes();
  port_ = options.port == 0 ? server_->bind_to_any_port(host_) : options.port;
  if (options.port != 0 && !server_->bind_to_port(host_, port_)) port_ = -1;
  if (port_ <= 0) throw std::runtime_error("cannot listen on " + host_ + ":" + std::to_string(options.port));
  thread_ = std::thread([this] { server_->listen_after_bind(); });
}

ViewHttp::~ViewHttp() {
  hub_.close();  // ends every stream
  server_->stop();
  if (thread_.joinable()) thread_.join();
}

std::string ViewHttp::url() const { return "http://" + host_ + ":" + std::to_string(port_) + "/"; }

void ViewHttp::routes() {
  const bool live = replay_.empty();
  server_->Get("/api/info", [live](const httplib::Request&, httplib::Response& res) {
    res.set_content(std::string("{\"source\":\"") + (live ? "live" : "replay") + "\"}", "application/json");
  });
  server_->Get("/api/replay", [this](const httplib::Request&, httplib::Response& res) {
    if (replay_.empty()) {
      res.status = 404;
      return res.set_content("live view: no replay\n", "text/plain");
    }
    res.set_content(replay_, "application/json");
  });
  server_->Get("/api/stream", [this](const httplib::Request& req, httplib::Response& res) {
    auto watch = std::make_shared<SseHub::Watch>(hub_);
    // A reconnecting page resumes the log after the last entry it got.
    // An id that is not a number starts from the beginning.
    const std::string last = req.get_header_value("Last-Event-ID");
    size_t id = 0;
    if (std::from_chars(last.data(), last.data() + last.size(), id).ec == std::errc{}) watch->cursor.log = id + 1;
    res.set_header("Cache-Control", "no-cache");
    res.set_chunked_content_provider("text/event-stream", [this, watch](size_t, httplib::DataSink& sink) {
      std::string out = hub_.next(watch->cursor, std::chrono::seconds(1));
      if (hub_.closed()) return false;
      if (out.empty()) out = ": idle\n\n";  // a comment: finds closed connections
      return sink.write(out.data(), out.size());
    });
  });
  server_->Post("/api/input", [this](const httplib::Request& req, httplib::Response& res) {
    std::string error;
    const auto params = params_of(req);
    const auto kart = params.find("kart");
    const auto input = parse_drive_input(params, error);
    uint32_t id = 0;
    if (kart == params.end() || kart->second.empty() ||
        kart->second.find_first_not_of("0123456789") != std::string::npos || kart->second.size() > 9)
      error = "kart: a kart id is required";
    else
      id = static_cast<uint32_t>(std::stoul(kart->second));
    if (error.empty() && input && on_input_(id, *input, error)) {
      res.status = 204;
      return;
    }
    ++bad_inputs_;
    std::lock_guard lock(bad_log_mutex_);
    if (bad_log_.allow()) spdlog::warn("rejected input ({} so far): {}", bad_inputs_.load(), error);
    res.status = 400;
    res.set_content(error + "\n", "text/plain");
  });
}

}  // namespace pitwall::view
