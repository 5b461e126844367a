#include "tools/train/poca/networks.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace pitwall::train::poca {

Normalizer::Normalizer(int size, double clip)
    : mean_(static_cast<size_t>(size), 0.0), m2_(static_cast<size_t>(size), 0.0), clip_(clip) {
  refresh();
}

void Normalizer::update(const float* rows, int count) {
  if (count <= 0) return;
  const size_t n = mean_.size();
  std::vector<double> bmean(n, 0.0), bm2(n, 0.0);
  for (int r = 0; r < count; ++r)
    for (size_t j = 0; j < n; ++j) bmean[j] += rows[static_cast<size_t>(r) * n + j];
  for (auto& m : bmean) m /= count;
  for (int r = 0; r < count; ++r)
    for (size_t j = 0; j < n; ++j) {
      const double d = rows[static_cast<size_t>(r) * n + j] - bmean[j];
      bm2[j] += d * d;
    }
  const double total = count_ + count;
  for (size_t j = 0; j < n; ++j) {
    const double delta = bmean[j] - mean_[j];
    mean_[j] += delta * count / total;
    m2_[j] += bm2[j] + delta * delta * count_ * count / total;
  }
  count_ = total;
  refresh();
}

void Normalizer::refresh() {
  const size_t n = mean_.size();
  std::vector<float> m(n), inv(n);
  for (size_t j = 0; j < n; ++j) {
    const double var = count_ > 1.0 ? m2_[j] / count_ : 1.0;
    m[j] = static_cast<float>(mean_[j]);
    inv[j] = static_cast<float>(1.0 / std::sqrt(var + kEpsilon));
  }
  mean_t_ = torch::tensor(m);
  inv_std_t_ = torch::tensor(inv);
}

torch::Tensor Normalizer::apply(const torch::Tensor& x) const {
  auto y = (x - mean_t_) * inv_std_t_;
  return clip_ > 0 ? y.clamp(-clip_, clip_) : y;
}

void Normalizer::save(torch::serialize::OutputArchive& a, const std::string& key) const {
  a.write(key + ".mean", torch::tensor(mean_, torch::kFloat64));
  a.write(key + ".m2", torch::tensor(m2_, torch::kFloat64));
  a.write(key + ".count", torch::tensor({count_}, torch::kFloat64));
}

void Normalizer::load(torch::serialize::InputArchive& a, const std::string& key) {
  torch::Tensor mean, m2, count;
  a.read(key + ".mean", mean);
  a.read(key + ".m2", m2);
  a.read(key + ".count", count);
  if (mean.numel() != static_cast<int64_t>(mean_.size()))
    throw std::runtime_error("checkpoint: normalizer size does not match");
  for (size_t j = 0; j < mean_.size(); ++j) {
    mean_[j] = mean[static_cast<int64_t>(j)].item<double>();
    m2_[j] = m2[static_cast<int64_t>(j)].item<double>();
  }
  count_ = count[0].item<double>();
  refresh();
}

void Normalizer::to_proto(proto::Normalizer& out) const {
  out.Clear();
  for (size_t j = 0; j < mean_.size(); ++j) {
    out.add_mean(static_cast<float>(mean_[j]));
    out.add_variance(static_cast<float>(count_ > 1.0 ? m2_[j] / count_ : 1.0));
  }
  out.set_epsilon(static_cast<float>(kEpsilon));
  out.set_clip(static_cast<float>(clip_));
}

void Normalizer::from_proto(const proto::Normalizer& in, double count) {
  if (in.mean_size() != size() || in.variance_size() != size())
    throw std::invalid_argument("policy: its normaliser has " + std::to_string(in.mean_size()) + " inputs, the actor " +
                                std::to_string(size()));
  count_ = std::max(count, 2.0);
  for (size_t j = 0; j < mean_.size(); ++j) {
    mean_[j] = in.mean(static_cast<int>(j));
    m2_[j] = static_cast<double>(in.variance(static_cast<int>(j))) * count_;
  }
  refresh();
}

ActorImpl::ActorImpl(int inputs, int hidden, int layers, double init_log_std, double init_last_logit_bias) {
  body = torch::nn::Sequential();
  int in = inputs;
  for (int l = 0; l < layers; ++l) {
    body->push_back(torch::nn::Linear(in, hidden));
    body->push_back(torch::nn::ReLU());
    in = hidden;
  }
  torch::nn::Linear out(in, 4);
  {
    torch::NoGradGuard guard;
    out->bias[3].fill_(init_last_logit_bias);
  }
  body->push_back(out);
  register_module("body", body);
  log_std = register_parameter("log_std", torch::full({1}, init_log_std));
}

torch::Tensor ActorImpl::forward(const torch::Tensor& x) { return body->forward(x); }

namespace {

// The actor's linear layers in order, each with whether a ReLU follows it.
std::vector<std::pair<torch::nn::LinearImpl*, bool>> linear_layers(Actor& actor) {
  std::vector<std::pair<torch::nn::LinearImpl*, bool>> out;
  const auto& children = actor->body->children();
  for (size_t c = 0; c < children.size(); ++c)
    if (auto* lin = children[c]->as<torch::nn::LinearImpl>())
      out.emplace_back(lin, c + 1 < children.size() && children[c + 1]->as<torch::nn::ReLUImpl>() != nullptr);
  return out;
}

proto::DenseLayer::Activation activation(bool relu) {
  return relu ? proto::DenseLayer::RELU : proto::DenseLayer::IDENTITY;
}

void check_layer(const proto::DenseLayer& l, size_t k, const torch::nn::LinearImpl& lin, bool relu) {
  if (static_cast<int64_t>(l.outputs()) != lin.weight.size(0) ||
      static_cast<int64_t>(l.inputs()) != lin.weight.size(1) || l.weights_size() != lin.weight.numel() ||
      l.bias_size() != lin.bias.numel() || l.activation() != activation(relu))
    throw std::invalid_argument("policy: layer " + std::to_string(k) + " is " + std::to_string(l.inputs()) + " -> " +
                                std::to_string(l.outputs()) + ", the actor's " + std::to_string(lin.weight.size(1)) +
                                " -> " + std::to_string(lin.weight.size(0)) + " (or its activation differs)");
}

}  // namespace

void export_actor(Actor& actor, const Normalizer& normalizer, proto::Policy& out) {
  normalizer.to_proto(*out.mutable_input_normalizer());
  out.clear_layers();
  for (const auto& [lin, relu] : linear_layers(actor)) {
    auto w = lin->weight.detach().contiguous();
    auto b = lin->bias.detach().contiguous();
    auto* l = out.add_layers();
    l->set_outputs(static_cast<uint32_t>(w.size(0)));
    l->set_inputs(static_cast<uint32_t>(w.size(1)));
    l->mutable_weights()->Add(w.data_ptr<float>(), w.data_ptr<float>() + w.numel());
    l->mutable_bias()->Add(b.data_ptr<float>(), b.data_ptr<float>() + b.numel());
    l->set_activation(activation(relu));
  }
}

void import_actor(const proto::Policy& in, double count, Actor& actor, Normalizer& normalizer) {
  const auto layers = linear_layers(actor);
  if (in.layers_size() != static_cast<int>(layers.size()))
    throw std::invalid_argument("policy: " + std::to_string(in.layers_size()) + " layers, the actor has " +
                                std::to_string(layers.size()));
  for (size_t k = 0; k < layers.size(); ++k)
    check_layer(in.layers(static_cast<int>(k)), k, *layers[k].first, layers[k].second);
  normalizer.from_proto(in.input_normalizer(), count);  // checks its size before it changes anything
  torch::NoGradGuard guard;
  for (size_t k = 0; k < layers.size(); ++k) {
    const proto::DenseLayer& l = in.layers(static_cast<int>(k));
    auto& w = layers[k].first->weight;
    w.copy_(torch::tensor(std::vector<float>(l.weights().begin(), l.weights().end())).view_as(w));
    layers[k].first->bias.copy_(torch::tensor(std::vector<float>(l.bias().begin(), l.bias().end())));
  }
}

torch::Tensor action_features(const torch::Tensor& steer, const torch::Tensor& pedal) {
  auto s = steer.clamp(-1.0, 1.0).unsqueeze(-1);
  auto p = torch::one_hot(pedal.to(torch::kLong), 3).to(torch::kFloat32);
  return torch::cat({s, p}, -1);
}

CriticImpl::CriticImpl(int inputs, int hidden_size) : hidden(hidden_size) {
  obs_encoder =
      register_module("obs_encoder", torch::nn::Sequential(torch::nn::Linear(inputs, hidden), torch::nn::ReLU()));
  obs_action_encoder =
      register_module("obs_action_encoder",
                      torch::nn::Sequential(torch::nn::Linear(inputs + kActionFeatures, hidden), torch::nn::ReLU()));
  query = register_module("query", torch::nn::Linear(hidden, hidden));
  key = register_module("key", torch::nn::Linear(hidden, hidden));
  val = register_module("val", torch::nn::Linear(hidden, hidden));
  mix = register_module("mix", torch::nn::Linear(hidden, hidden));
  norm = register_module("norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({hidden})));
  head = register_module("head", torch::nn::Sequential(torch::nn::Linear(hidden, hidden), torch::nn::ReLU(),
                                                       torch::nn::Linear(hidden, hidden), torch::nn::ReLU(),
                                                       torch::nn::Linear(hidden, 1)));
}

torch::Tensor CriticImpl::attend(const torch::Tensor& x, const torch::Tensor& mask) {
  // Residual self-attention over the active entities, then their mean.
  auto q = query(x), k = key(x), v = val(x);
  auto scores = torch::matmul(q, k.transpose(1, 2)) / std::sqrt(static_cast<double>(hidden));  // [B, G, G]
  scores = scores.masked_fill(mask.unsqueeze(1) < 0.5, -1e9);
  auto y = norm(x + mix(torch::matmul(torch::softmax(scores, -1), v)));
  auto m = mask.unsqueeze(-1);
  auto pooled = (y * m).sum(1) / m.sum(1).clamp_min(1.0);
  return head->forward(pooled).squeeze(-1);
}

torch::Tensor CriticImpl::value(const torch::Tensor& obs, const torch::Tensor& mask) {
  return attend(obs_encoder->forward(obs), mask);
}

torch::Tensor CriticImpl::baseline(const torch::Tensor& obs, const torch::Tensor& actions, const torch::Tensor& mask) {
  const int64_t G = obs.size(1);
  auto self = obs_encoder->forward(obs);
  auto others = obs_action_encoder->forward(torch::cat({obs, actions}, -1));
  std::vector<torch::Tensor> out;
  for (int64_t i = 0; i < G; ++i) {
    auto sel = torch::zeros({1, G, 1});
    sel[0][i][0] = 1.0;
    auto m = mask.clone();
    m.select(1, i).fill_(1.0);
    out.push_back(attend(sel * self + (1 - sel) * others, m));
  }
  return torch::stack(out, 1);
}

}  // namespace pitwall::train::poca
