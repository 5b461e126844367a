#include "agents/policy/mlp.h"

#include <cmath>
#include <fstream>
#include <stdexcept>

namespace pitwall {

Mlp Mlp::from_proto(const proto::Policy& p) {
  Mlp m;
  if (p.layers_size() == 0) throw std::invalid_argument("policy '" + p.name() + "': no layers");
  m.inputs_ = static_cast<int>(p.layers(0).inputs());
  const auto& norm = p.input_normalizer();
  m.mean_ = Eigen::VectorXf::Zero(m.inputs_);
  m.inv_std_ = Eigen::VectorXf::Ones(m.inputs_);
  if (norm.mean_size() > 0) {
    if (norm.mean_size() != m.inputs_ || norm.variance_size() != m.inputs_)
      throw std::invalid_argument("policy '" + p.name() + "': input_normalizer has " +
                                  std::to_string(norm.mean_size()) + " means for " + std::to_string(m.inputs_) +
                                  " inputs");
    for (int i = 0; i < m.inputs_; ++i) {
      m.mean_[i] = norm.mean(i);
      m.inv_std_[i] = 1.0f / std::sqrt(norm.variance(i) + norm.epsilon());
    }
  }
  m.clip_ = norm.clip();
  m.normalized_.resize(m.inputs_);
  int width = m.inputs_;
  for (int l = 0; l < p.layers_size(); ++l) {
    const auto& d = p.layers(l);
    const std::string where = "policy '" + p.name() + "': layers[" + std::to_string(l) + "]";
    if (static_cast<int>(d.inputs()) != width)
      throw std::invalid_argument(where + ": " + std::to_string(d.inputs()) + " inputs after a layer of " +
                                  std::to_string(width));
    if (d.weights_size() != static_cast<int>(d.inputs() * d.outputs()) ||
        d.bias_size() != static_cast<int>(d.outputs()))
      throw std::invalid_argument(where + ": weights/bias sizes do not match " + std::to_string(d.outputs()) + " x " +
                                  std::to_string(d.inputs()));
    Layer layer;
    layer.w = Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        d.weights().data(), d.outputs(), d.inputs());
    layer.b = Eigen::Map<const Eigen::VectorXf>(d.bias().data(), d.outputs());
    layer.activation = d.activation();
    layer.out.resize(d.outputs());
    m.layers_.push_back(std::move(layer));
    width = static_cast<int>(d.outputs());
  }
  return m;
}

Mlp Mlp::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  proto::Policy p;
  if (!in || !p.ParseFromIstream(&in)) throw std::invalid_argument(path + ": not a policy file");
  return from_proto(p);
}

const Eigen::VectorXf& Mlp::forward(const Eigen::Ref<const Eigen::VectorXf>& x) {
  normalized_.array() = (x.array() - mean_.array()) * inv_std_.array();
  if (clip_ > 0) normalized_ = normalized_.cwiseMax(-clip_).cwiseMin(clip_);
  const Eigen::VectorXf* in = &normalized_;
  for (auto& l : layers_) {
    l.out.noalias() = l.w * *in;
    l.out += l.b;
    switch (l.activation) {
      case proto::DenseLayer::RELU:
        l.out = l.out.cwiseMax(0.0f);
        break;
      case proto::DenseLayer::TANH:
        l.out = l.out.array().tanh();
        break;
      case proto::DenseLayer::SWISH:
        l.out = l.out.array() / (1.0f + (-l.out.array()).exp());
        break;
      default:
        break;
    }
    in = &l.out;
  }
  return *in;
}

}  // namespace pitwall
