// The Eigen forward pass of exported policies, against hand-computed values.
#include <doctest/doctest.h>

#include <cmath>

#include "agents/policy/mlp.h"

using namespace pitwall;

namespace {

proto::DenseLayer* layer(proto::Policy& p, int in, int out, std::initializer_list<float> w,
                         std::initializer_list<float> b, proto::DenseLayer::Activation act) {
  auto* l = p.add_layers();
  l->set_inputs(static_cast<uint32_t>(in));
  l->set_outputs(static_cast<uint32_t>(out));
  for (float v : w) l->add_weights(v);
  for (float v : b) l->add_bias(v);
  l->set_activation(act);
  return l;
}

}  // namespace

TEST_CASE("a 2-2-1 network with normalisation gives the hand-computed output") {
  proto::Policy p;
  p.set_name("tiny");
  auto* n = p.mutable_input_normalizer();
  n->add_mean(1.0f), n->add_mean(-2.0f);
  n->add_variance(4.0f), n->add_variance(1.0f);
  n->set_epsilon(0.0f);
  // Hidden: W = [[1, -1], [0.5, 2]], b = [0, -1], ReLU. Output: [2, -3], b = 0.5, tanh.
  layer(p, 2, 2, {1, -1, 0.5f, 2}, {0, -1}, proto::DenseLayer::RELU);
  layer(p, 2, 1, {2, -3}, {0.5f}, proto::DenseLayer::TANH);
  Mlp m = Mlp::from_proto(p);
  CHECK(m.inputs() == 2);
  CHECK(m.outputs() == 1);
  // x = (5, -1): normalised ((5 - 1) / 2, (-1 + 2) / 1) = (2, 1).
  // hidden = relu(2 - 1, 1 + 2 - 1) = (1, 2); out = tanh(2 - 6 + 0.5) = tanh(-3.5).
  Eigen::VectorXf x(2);
  x << 5, -1;
  CHECK(m.forward(x)(0) == doctest::Approx(std::tanh(-3.5)).epsilon(1e-6));
  // x = (1, -2): normalised (0, 0); hidden = relu(0, -1) = (0, 0); out = tanh(0.5).
  x << 1, -2;
  CHECK(m.forward(x)(0) == doctest::Approx(std::tanh(0.5)).epsilon(1e-6));
}

TEST_CASE("clipping and swish") {
  proto::Policy p;
  auto* n = p.mutable_input_normalizer();
  n->add_mean(0), n->add_variance(1), n->set_clip(3.0f);
  layer(p, 1, 1, {1}, {0}, proto::DenseLayer::SWISH);
  Mlp m = Mlp::from_proto(p);
  Eigen::VectorXf x(1);
  x << 10;  // clipped to 3; swish(3) = 3 / (1 + e^-3)
  CHECK(m.forward(x)(0) == doctest::Approx(3.0 / (1.0 + std::exp(-3.0))).epsilon(1e-6));
}

TEST_CASE("shapes that do not fit are rejected, naming the layer") {
  proto::Policy p;
  p.set_name("bad");
  layer(p, 2, 2, {1, 0, 0, 1}, {0, 0}, proto::DenseLayer::RELU);
  layer(p, 3, 1, {1, 1, 1}, {0}, proto::DenseLayer::IDENTITY);
  CHECK_THROWS_WITH_AS(Mlp::from_proto(p), doctest::Contains("layers[1]: 3 inputs after a layer of 2"),
                       std::invalid_argument);
  proto::Policy q;
  layer(q, 2, 2, {1, 0, 0}, {0, 0}, proto::DenseLayer::RELU);
  CHECK_THROWS_AS(Mlp::from_proto(q), std::invalid_argument);
  CHECK_THROWS_AS(Mlp::from_proto(proto::Policy{}), std::invalid_argument);
}
