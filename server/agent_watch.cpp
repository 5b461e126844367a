#include "server/agent_watch.h"

#include <spdlog/spdlog.h>

#include <fstream>
#include <sstream>

namespace pitwall::sim {

bool process_running(uint32_t pid) {
  if (pid == 0) return false;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text;
  if (!std::getline(stat, text)) return false;
  // "PID (COMM) S ...": the state follows the last ')'.
  const auto close = text.rfind(')');
  if (close == std::string::npos || close + 2 >= text.size()) return false;
  const char state = text[close + 2];
  return state != 'Z' && state != 'X' && state != 'x';
}

AgentWatch::AgentWatch(size_t karts, std::string own_host, Running running)
    : own_host_(std::move(own_host)), running_(std::move(running)), agents_(karts) {}

std::optional<size_t> AgentWatch::kart_of(const dds::Guid& participant) const {
  for (size_t i = 0; i < agents_.size(); ++i)
    if (agents_[i].joined && agents_[i].participant == participant) return i;
  return std::nullopt;
}

void AgentWatch::joined(size_t kart, const dds::Guid& participant, const std::string& host, uint32_t pid) {
  std::lock_guard lock(mutex_);
  Agent& a = agents_[kart];
  a.joined = true;
  a.participant = participant;
  a.local = host == own_host_;
  a.pid = pid;
}

void AgentWatch::writer(dds_instance_handle_t writer, const std::optional<dds::Guid>& participant, bool alive,
                        time_point now) {
  std::lock_guard lock(mutex_);
  auto it = writers_.find(writer);
  if (it == writers_.end()) {
    const auto kart = participant ? kart_of(*participant) : std::nullopt;
    if (!kart) return;  // not a kart's agent
    it = writers_.emplace(writer, *kart).first;
  }
  Agent& a = agents_[it->second];
  if (a.lively && !alive) a.lost_at = now;
  a.lively = alive;
}

bool AgentWatch::all_writers_live() const {
  std::lock_guard lock(mutex_);
  for (const auto& a : agents_)
    if (a.joined && !a.lively) return false;
  return true;
}

std::vector<bool> AgentWatch::live_writers() const {
  std::lock_guard lock(mutex_);
  std::vector<bool> out;
  for (const auto& a : agents_) out.push_back(a.joined && a.lively);
  return out;
}

bool AgentWatch::joined(size_t kart) const {
  std::lock_guard lock(mutex_);
  return agents_[kart].joined;
}

const dds::Guid& AgentWatch::participant(size_t kart) const {
  std::lock_guard lock(mutex_);
  return agents_[kart].participant;
}

std::vector<bool> AgentWatch::alive() {
  std::lock_guard lock(mutex_);
  std::vector<bool> out(agents_.size(), true);
  for (size_t i = 0; i < agents_.size(); ++i) {
    const Agent& a = agents_[i];
    if (a.lively || !a.joined) continue;
    out[i] = a.local && running_(a.pid);
  }
  return out;
}

}  // namespace pitwall::sim
