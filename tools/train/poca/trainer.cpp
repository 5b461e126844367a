#include "tools/train/poca/trainer.h"

#include <dlfcn.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "tools/train/poca/returns.h"

namespace pitwall::train::poca {
namespace {

const double kHalfLog2Pi = 0.5 * std::log(2.0 * std::numbers::pi);

torch::Tensor blob(std::vector<float>& v, at::IntArrayRef shape) {
  return torch::from_blob(v.data(), shape, torch::kFloat32);
}

std::vector<float> flatten(const std::vector<torch::Tensor>& ts) {
  std::vector<float> out;
  for (const auto& t : ts) {
    auto c = t.detach().contiguous().to(torch::kFloat32);
    out.insert(out.end(), c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
  }
  return out;
}

}  // namespace

void set_compute_threads(int threads) {
  torch::set_num_threads(threads);
  if (auto* set_blas_threads = reinterpret_cast<void (*)(int)>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads")))
    set_blas_threads(threads);
}

Estimates estimate(CriticImpl& critic, const torch::Tensor& critic_obs, const torch::Tensor& actions,
                   const torch::Tensor& mask, const std::vector<uint8_t>& active, const std::vector<float>& reward,
                   int T, int E, double gamma, double lambda) {
  const int64_t N = critic_obs.size(0);
  const int G = static_cast<int>(critic_obs.size(1));
  if (N != static_cast<int64_t>(T) * E || active.size() != static_cast<size_t>(N * G) || reward.size() != active.size())
    throw std::invalid_argument("estimate: a rollout of T x E group-steps of G agents was expected");
  Estimates est;
  est.value.resize(static_cast<size_t>(N));
  est.baseline.resize(static_cast<size_t>(N * G));
  {
    torch::NoGradGuard guard;
    for (int64_t b = 0; b < N; b += 4096) {
      const int64_t e = std::min<int64_t>(N, b + 4096);
      auto v = critic.value(critic_obs.slice(0, b, e), mask.slice(0, b, e)).contiguous();
      auto q = critic.baseline(critic_obs.slice(0, b, e), actions.slice(0, b, e), mask.slice(0, b, e)).contiguous();
      for (int64_t k = b; k < e; ++k) {
        est.value[static_cast<size_t>(k)] = v[k - b].item<float>();
        for (int i = 0; i < G; ++i) est.baseline[static_cast<size_t>(k * G + i)] = q[k - b][i].item<float>();
      }
    }
  }
  est.returns.assign(static_cast<size_t>(N * G), 0.0f);
  est.advantages.assign(static_cast<size_t>(N * G), 0.0f);
  for (int e = 0; e < E; ++e) {
    std::vector<uint8_t> act_e(static_cast<size_t>(T * G));
    std::vector<double> rew_e(static_cast<size_t>(T * G)), val_e(static_cast<size_t>(T));
    for (int t = 0; t < T; ++t) {
      val_e[static_cast<size_t>(t)] = est.value[static_cast<size_t>(t * E + e)];
      for (int i = 0; i < G; ++i) {
        const size_t src = static_cast<size_t>((t * E + e) * G + i);
        act_e[static_cast<size_t>(t * G + i)] = active[src];
        rew_e[static_cast<size_t>(t * G + i)] = reward[src];
      }
    }
    for (const auto& a : group_returns(T, G, act_e, rew_e, val_e, gamma, lambda))
      for (size_t k = 0; k < a.steps.size(); ++k) {
        const size_t at = static_cast<size_t>((a.steps[k] * E + e) * G + a.agent);
        est.returns[at] = static_cast<float>(a.returns[k]);
        est.advantages[at] = static_cast<float>(a.returns[k] - est.baseline[at]);
      }
  }
  return est;
}

Trainer::Trainer(VecEnv& env, const TrainerOptions& options)
    : env_(env), options_(options), obs_size_(env.obs_size()), critic_size_(env.critic_obs_size()) {
  if (critic_size_ < 1 || critic_size_ > obs_size_)
    throw std::invalid_argument("critic_obs_size must be in [1, obs_size]");
  // One thread for libtorch and for the BLAS under it: the update is then
  // the same on every machine (BLAS results depend on its thread count), and
  // on 2 cores two torch threads made it 4x slower (docs/performance.md). Run
  // trainings side by side to use more cores.
  set_compute_threads(1);
  torch::manual_seed(options_.seed);
  const auto& p = options_.poca;
  actor_ = Actor(obs_size_, static_cast<int>(p.hidden()), static_cast<int>(p.layers()), p.init_log_std(),
                 p.init_last_logit_bias());
  critic_ = Critic(critic_size_, static_cast<int>(p.critic_hidden()));
  normalizer_ = std::make_unique<Normalizer>(obs_size_, p.normalizer_clip());
  std::vector<torch::Tensor> params = actor_->parameters();
  for (auto& t : critic_->parameters()) params.push_back(t);
  optimizer_ = std::make_unique<torch::optim::Adam>(params, torch::optim::AdamOptions(p.learning_rate()));
  rng_.seed(options_.seed);
}

void Trainer::act(Actor& actor, const Normalizer& norm, const float* obs, int rows, Sampled& out) {
  out.steer.resize(static_cast<size_t>(rows));
  out.logp.resize(static_cast<size_t>(rows));
  out.pedal.resize(static_cast<size_t>(rows));
  if (rows == 0) return;
  torch::NoGradGuard guard;
  auto x = torch::from_blob(const_cast<float*>(obs), {rows, obs_size_}, torch::kFloat32);
  auto y = actor->forward(norm.apply(x)).contiguous();
  const float* o = y.data_ptr<float>();
  const double log_std = actor->log_std.item<double>(), sigma = std::exp(log_std);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> unif(0.0, 1.0);
  for (int r = 0; r < rows; ++r) {
    const float* row = o + 4 * r;
    const double eps = gauss(rng_);
    const double steer = row[0] + sigma * eps;
    const double m = std::max({row[1], row[2], row[3]});
    double z = 0.0;
    std::array<double, 3> pr{};
    for (int k = 0; k < 3; ++k) z += pr[static_cast<size_t>(k)] = std::exp(row[1 + k] - m);
    const double u = unif(rng_) * z;
    int pedal = 2;
    double acc = 0.0;
    for (int k = 0; k < 3; ++k) {
      acc += pr[static_cast<size_t>(k)];
      if (u < acc) {
        pedal = k;
        break;
      }
    }
    out.steer[static_cast<size_t>(r)] = static_cast<float>(steer);
    out.pedal[static_cast<size_t>(r)] = pedal;
    out.logp[static_cast<size_t>(r)] =
        static_cast<float>(-0.5 * eps * eps - log_std - kHalfLog2Pi + std::log(pr[static_cast<size_t>(pedal)] / z));
  }
}

Losses poca_loss(const LossInputs& in, const LossWeights& w) {
  const auto& m = in.mask;
  auto msum = m.sum().clamp_min(1.0);
  auto mu = in.actor_out.select(-1, 0);
  auto logits = in.actor_out.slice(-1, 1, 4);
  auto z = (in.steer - mu) * torch::exp(-in.log_std);
  auto logsm = torch::log_softmax(logits, -1);
  auto lp = -0.5 * z * z - in.log_std - kHalfLog2Pi + logsm.gather(-1, in.pedal.unsqueeze(-1)).squeeze(-1);
  auto ratio = torch::exp(lp - in.old_logp);
  auto a = in.advantages;
  auto a_mean = (a * m).sum() / msum;
  auto a_std = torch::sqrt((((a - a_mean) * m).pow(2)).sum() / msum + 1e-8);
  a = (a - a_mean) / a_std;
  auto surr = torch::min(ratio * a, torch::clamp(ratio, 1.0 - w.epsilon, 1.0 + w.epsilon) * a);
  Losses out;
  out.policy = -(surr * m).sum() / msum;
  auto ent_d = -(torch::exp(logsm) * logsm).sum(-1);
  out.entropy = ((ent_d + 0.5 + kHalfLog2Pi + in.log_std) * m).sum() / msum;
  auto target = (in.returns * m).sum(1) / m.sum(1).clamp_min(1.0);
  out.value = (in.value - target).pow(2).mean();
  out.baseline = ((in.baseline - in.returns).pow(2) * m).sum() / msum;
  out.total = out.policy + w.value_coef * (out.value + out.baseline) - w.beta * out.entropy;
  return out;
}

proto::TrainRecord Trainer::iterate() {
  const auto start = std::chrono::steady_clock::now();
  Rollout ro = roll_out();
  const auto rolled = std::chrono::steady_clock::now();
  uint64_t new_steps = 0;
  for (uint8_t a : ro.active) new_steps += a;
  const LossSums sums = update(ro);
  learn_normalizer(ro);
  if (critic_only_ > 0) --critic_only_;

  steps_ += new_steps;
  ++iteration_;
  if (options_.self_play.snapshot_every() > 0 && iteration_ % options_.self_play.snapshot_every() == 0) snapshot();
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  elapsed_ += secs;
  proto::TrainRecord rec = record(sums);
  rec.set_steps_per_s(secs > 0 ? static_cast<double>(new_steps) / secs : 0.0);
  rec.set_rollout_s(std::chrono::duration<double>(rolled - start).count());
  rec.set_update_s(secs - rec.rollout_s());
  return rec;
}

std::vector<int> Trainer::choose_opponents() {
  std::vector<int> opponent(static_cast<size_t>(env_.envs()), -1);
  std::uniform_real_distribution<double> unif(0.0, 1.0);
  for (auto& o : opponent)
    if (!pool_.empty() && unif(rng_) >= options_.self_play.latest_ratio())
      o = std::uniform_int_distribution<int>(0, static_cast<int>(pool_.size()) - 1)(rng_);
  return opponent;
}

void Trainer::act_opponents(const std::vector<int>& opponent, std::vector<AgentAction>& oa) {
  const int E = env_.envs(), O = env_.opponents(), D = obs_size_;
  for (int who = -1; who < static_cast<int>(pool_.size()); ++who) {
    std::vector<int> envs;
    for (int e = 0; e < E; ++e)
      if (opponent[static_cast<size_t>(e)] == who && !env_.over[static_cast<size_t>(e)]) envs.push_back(e);
    if (envs.empty()) continue;
    rows_.resize(envs.size() * static_cast<size_t>(O * D));
    for (size_t k = 0; k < envs.size(); ++k)
      std::copy_n(&env_.opponent_obs[static_cast<size_t>(envs[k] * O * D)], O * D,
                  &rows_[k * static_cast<size_t>(O * D)]);
    const int count = static_cast<int>(envs.size()) * O;
    if (who < 0)
      act(actor_, *normalizer_, rows_.data(), count, sampled_opponents_);
    else
      act(pool_[static_cast<size_t>(who)].actor, *pool_[static_cast<size_t>(who)].normalizer, rows_.data(), count,
          sampled_opponents_);
    const Sampled& so = sampled_opponents_;
    for (size_t k = 0; k < envs.size(); ++k)
      for (int j = 0; j < O; ++j) {
        const size_t src = k * static_cast<size_t>(O) + static_cast<size_t>(j);
        oa[static_cast<size_t>(envs[k] * O + j)] = AgentAction{so.steer[src], so.pedal[src]};
      }
  }
}

Trainer::Rollout Trainer::roll_out() {
  const int E = env_.envs(), G = env_.learners(), O = env_.opponents();
  env_.reset(options_.seed * 1000003ULL + iteration_);
  // Who drives each env's opponents: -1 the current actor, k the pool's k-th snapshot.
  const std::vector<int> opponent = choose_opponents();
  Rollout ro;
  std::vector<AgentAction> la(static_cast<size_t>(E * G)), oa(static_cast<size_t>(E * O));
  Sampled s;
  while (!env_.all_over()) {
    ro.obs.insert(ro.obs.end(), env_.obs.begin(), env_.obs.end());
    ro.active.insert(ro.active.end(), env_.active.begin(), env_.active.end());
    act(actor_, *normalizer_, env_.obs.data(), E * G, s);
    for (int k = 0; k < E * G; ++k)
      la[static_cast<size_t>(k)] = AgentAction{s.steer[static_cast<size_t>(k)], s.pedal[static_cast<size_t>(k)]};
    ro.steer.insert(ro.steer.end(), s.steer.begin(), s.steer.end());
    ro.pedal.insert(ro.pedal.end(), s.pedal.begin(), s.pedal.end());
    ro.logp.insert(ro.logp.end(), s.logp.begin(), s.logp.end());
    if (O > 0) act_opponents(opponent, oa);
    env_.step(la, oa);
    ro.reward.insert(ro.reward.end(), env_.reward.begin(), env_.reward.end());
    if (++ro.T > 1000000) throw std::runtime_error("an episode ran for a million steps: the environment never ends");
  }
  return ro;
}

Trainer::LossSums Trainer::update(Rollout& ro) {
  const int E = env_.envs(), G = env_.learners(), D = obs_size_;
  const int N = ro.T * E;  // group-steps
  const auto& p = options_.poca;
  // Values, baselines, returns and advantages.
  std::vector<float> mask_v(ro.active.begin(), ro.active.end());
  auto obs_t = normalizer_->apply(blob(ro.obs, {N, G, D})).contiguous();
  auto cobs_t = obs_t.slice(-1, 0, critic_size_).contiguous();  // what the critic sees
  auto mask_t = blob(mask_v, {N, G}).clone();
  auto steer_t = blob(ro.steer, {N, G}).clone();
  auto pedal_t = torch::tensor(ro.pedal, torch::kInt64).view({N, G});
  auto logp_t = blob(ro.logp, {N, G}).clone();
  auto acts_t = action_features(steer_t, pedal_t);
  Estimates est = estimate(*critic_, cobs_t, acts_t, mask_t, ro.active, ro.reward, ro.T, E, p.gamma(), p.lambda());
  auto ret_t = blob(est.returns, {N, G}).clone();
  auto adv_t = blob(est.advantages, {N, G}).clone();
  std::vector<int64_t> samples;
  for (int n = 0; n < N; ++n)
    for (int i = 0; i < G; ++i)
      if (ro.active[static_cast<size_t>(n * G + i)]) {
        samples.push_back(n);
        break;
      }

  // PPO epochs over the group-steps.
  const double lr = std::max(
      1e-10, p.learning_rate() * (1.0 - static_cast<double>(steps_) / static_cast<double>(options_.max_steps)));
  for (auto& group : optimizer_->param_groups()) static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
  const int64_t mb = std::max<int64_t>(1, static_cast<int64_t>(p.batch_size()) / G);
  const LossWeights weights{p.epsilon(), p.value_coef(), p.beta()};
  LossSums sums;
  for (uint32_t epoch = 0; epoch < p.epochs(); ++epoch) {
    std::shuffle(samples.begin(), samples.end(), rng_);
    for (size_t b = 0; b < samples.size(); b += static_cast<size_t>(mb)) {
      const size_t e = std::min(samples.size(), b + static_cast<size_t>(mb));
      auto idx = torch::tensor(
          std::vector<int64_t>(samples.begin() + static_cast<long>(b), samples.begin() + static_cast<long>(e)),
          torch::kInt64);
      const int64_t B = idx.size(0);
      auto co = cobs_t.index_select(0, idx);
      auto m = mask_t.index_select(0, idx);
      LossInputs in;
      in.actor_out = actor_->forward(obs_t.index_select(0, idx).view({B * G, D})).view({B, G, 4});
      in.log_std = actor_->log_std;
      in.steer = steer_t.index_select(0, idx);
      in.pedal = pedal_t.index_select(0, idx);
      in.old_logp = logp_t.index_select(0, idx);
      in.advantages = adv_t.index_select(0, idx);
      in.returns = ret_t.index_select(0, idx);
      in.mask = m;
      in.value = critic_->value(co, m);
      in.baseline = critic_->baseline(co, acts_t.index_select(0, idx), m);
      Losses l = poca_loss(in, weights);
      if (critic_only_ > 0) l.total = weights.value_coef * (l.value + l.baseline);
      step(l, sums);
    }
  }
  return sums;
}

void Trainer::step(const Losses& l, LossSums& sums) {
  optimizer_->zero_grad();
  l.total.backward();
  std::vector<torch::Tensor> params = actor_->parameters();
  for (auto& t : critic_->parameters()) params.push_back(t);
  torch::nn::utils::clip_grad_norm_(params, options_.poca.max_grad_norm());
  optimizer_->step();
  sums.policy += l.policy.item<double>();
  sums.value += l.value.item<double>();
  sums.baseline += l.baseline.item<double>();
  sums.entropy += l.entropy.item<double>();
  ++sums.batches;
}

void Trainer::learn_normalizer(const Rollout& ro) {
  // The normaliser learns from this rollout after the update, so the
  // update saw the inputs exactly as the rollout did.
  const int G = env_.learners(), D = obs_size_, N = ro.T * env_.envs();
  rows_.clear();
  for (int n = 0; n < N; ++n)
    for (int i = 0; i < G; ++i)
      if (ro.active[static_cast<size_t>(n * G + i)])
        rows_.insert(rows_.end(), ro.obs.begin() + static_cast<long>((n * G + i) * D),
                     ro.obs.begin() + static_cast<long>((n * G + i + 1) * D));
  normalizer_->update(rows_.data(), static_cast<int>(rows_.size() / static_cast<size_t>(D)));
}

proto::TrainRecord Trainer::record(const LossSums& sums) const {
  const EpisodeStats st = env_.stats();
  const int batches = sums.batches;
  proto::TrainRecord rec;
  rec.set_iteration(iteration_);
  rec.set_steps(steps_);
  rec.set_wall_s(wall_seconds());
  rec.set_mean_return(st.episodes ? st.return_sum / st.episodes : 0.0);
  rec.set_mean_length(st.episodes ? st.length_sum / st.episodes : 0.0);
  rec.set_finish_rate(st.episodes ? static_cast<double>(st.finished) / st.episodes : 0.0);
  rec.set_checkpoints(st.episodes ? st.checkpoints / st.episodes : 0.0);
  rec.set_collisions(st.episodes ? st.collisions / st.episodes : 0.0);
  rec.set_track_limits(st.episodes ? st.track_limits / st.episodes : 0.0);
  rec.set_value_loss(batches ? sums.value / batches : 0.0);
  rec.set_baseline_loss(batches ? sums.baseline / batches : 0.0);
  rec.set_policy_loss(batches ? sums.policy / batches : 0.0);
  rec.set_entropy(batches ? sums.entropy / batches : 0.0);
  return rec;
}

void Trainer::snapshot() {
  Snapshot snap;
  const auto& p = options_.poca;
  snap.actor = Actor(obs_size_, static_cast<int>(p.hidden()), static_cast<int>(p.layers()), p.init_log_std(),
                     p.init_last_logit_bias());
  {
    torch::NoGradGuard guard;
    auto src = actor_->parameters();
    auto dst = snap.actor->parameters();
    for (size_t k = 0; k < src.size(); ++k) dst[k].copy_(src[k]);
  }
  snap.normalizer = std::make_unique<Normalizer>(*normalizer_);
  pool_.push_back(std::move(snap));
  if (pool_.size() > options_.self_play.pool()) pool_.erase(pool_.begin());
}

void Trainer::save(const std::string& path) const {
  torch::serialize::OutputArchive a;
  torch::serialize::OutputArchive actor, critic, optim;
  actor_->save(actor);
  critic_->save(critic);
  optimizer_->save(optim);
  a.write("actor", actor);
  a.write("critic", critic);
  a.write("optimizer", optim);
  normalizer_->save(a, "normalizer");
  a.write("counters", torch::tensor({static_cast<int64_t>(iteration_), static_cast<int64_t>(steps_),
                                     static_cast<int64_t>(critic_only_)},
                                    torch::kInt64));
  a.write("wall", torch::tensor({wall_seconds()}, torch::kFloat64));
  std::ostringstream rs;
  rs << rng_;
  const std::string r = rs.str();
  a.write("rng", torch::tensor(std::vector<uint8_t>(r.begin(), r.end()), torch::kUInt8));
  a.write("pool", torch::tensor({static_cast<int64_t>(pool_.size())}, torch::kInt64));
  for (size_t k = 0; k < pool_.size(); ++k) {
    torch::serialize::OutputArchive s;
    pool_[k].actor->save(s);
    a.write("pool" + std::to_string(k), s);
    pool_[k].normalizer->save(a, "pool" + std::to_string(k) + ".normalizer");
  }
  const std::string tmp = path + ".tmp";
  a.save_to(tmp);
  std::filesystem::rename(tmp, path);
}

void Trainer::load(const std::string& path) {
  torch::serialize::InputArchive a;
  a.load_from(path);
  read_networks(a);
  torch::serialize::InputArchive optim;
  a.read("optimizer", optim);
  optimizer_->load(optim);
  torch::Tensor counters, wall, rng, pool;
  a.read("counters", counters);
  a.read("wall", wall);
  a.read("rng", rng);
  a.read("pool", pool);
  iteration_ = static_cast<uint64_t>(counters[0].item<int64_t>());
  steps_ = static_cast<uint64_t>(counters[1].item<int64_t>());
  // Checkpoints written before the critic's warm-up existed hold two counters.
  critic_only_ = counters.numel() > 2 ? static_cast<uint32_t>(counters[2].item<int64_t>()) : 0;
  wall_before_ = wall[0].item<double>();
  elapsed_ = 0.0;
  rng = rng.contiguous();
  std::istringstream rs(std::string(rng.data_ptr<uint8_t>(), rng.data_ptr<uint8_t>() + rng.numel()));
  rs >> rng_;
  pool_.clear();
  const auto& p = options_.poca;
  for (int64_t k = 0; k < pool[0].item<int64_t>(); ++k) {
    Snapshot snap;
    snap.actor = Actor(obs_size_, static_cast<int>(p.hidden()), static_cast<int>(p.layers()), p.init_log_std(),
                       p.init_last_logit_bias());
    torch::serialize::InputArchive s;
    a.read("pool" + std::to_string(k), s);
    snap.actor->load(s);
    snap.normalizer = std::make_unique<Normalizer>(obs_size_, p.normalizer_clip());
    snap.normalizer->load(a, "pool" + std::to_string(k) + ".normalizer");
    pool_.push_back(std::move(snap));
  }
}

void Trainer::read_networks(torch::serialize::InputArchive& a) {
  torch::serialize::InputArchive actor, critic;
  a.read("actor", actor);
  a.read("critic", critic);
  actor_->load(actor);
  critic_->load(critic);
  normalizer_->load(a, "normalizer");
}

void Trainer::load_weights(const std::string& checkpoint) {
  torch::serialize::InputArchive a;
  a.load_from(checkpoint);
  read_networks(a);
  pool_.clear();
}

void Trainer::load_policy(const proto::Policy& policy, double count) {
  import_actor(policy, count, actor_, *normalizer_);
  pool_.clear();
  critic_only_ = options_.poca.critic_warmup();
}

proto::Policy Trainer::export_policy() const {
  proto::Policy out;
  Actor actor = actor_;
  export_actor(actor, *normalizer_, out);
  return out;
}

std::vector<float> Trainer::state_vector() const {
  std::vector<torch::Tensor> ts = actor_->parameters();
  for (auto& t : critic_->parameters()) ts.push_back(t);
  return flatten(ts);
}

}  // namespace pitwall::train::poca
